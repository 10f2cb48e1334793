// The `inner { sphere { } }` blocks (Listing 3 with lbm-mini's motion keys) -> moving spheres (no MPI).
#include "inner_block.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "lbm_block.hpp"
#include "povstream/config/parameter_file.hpp"
#include "povstream/config/povray_config.hpp"

using namespace povstream;
using Motion = lbm::MovingSphereParams::Motion;

namespace {

std::vector<lbm_mini::SphereSpec> read(const std::string& text) {
  const auto file = config::ParameterFile::parse(text, "t.prm");
  const auto settings = lbm_mini::read_lbm_block(*file.root().find_block("lbm"));
  config::Domain d = *config::find_domain(file);
  return lbm_mini::read_inner_blocks(file.root(), d, settings.params);
}

std::string error_of(const std::string& text) {
  try {
    read(text);
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

const char* kLbm = "lbm { domain <40,32,24>; dx 0.5; }\n";

}  // namespace

// The report's Listing 3, verbatim (`position L <'domainX'/2.0, ...>`): a sphere at rest in the middle.
TEST(InnerBlock, Listing3) {
  std::ifstream in(std::string(LBM_SOLVER_CASES) + "/../../tests/solver-mini/cases/listing03.prm");
  std::stringstream text;
  text << kLbm << in.rdbuf();
  const auto s = read(text.str());
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].physics.id, 1u);
  EXPECT_EQ(s[0].physics.position, (std::array<double, 3>{20, 16, 12}));
  EXPECT_DOUBLE_EQ(s[0].physics.radius, 3);
  EXPECT_DOUBLE_EQ(s[0].physics.density, 10);
  EXPECT_EQ(s[0].material, "myMaterial");
  EXPECT_EQ(s[0].vis_type, 1);
  EXPECT_EQ(s[0].physics.motion, Motion::Prescribed);
  EXPECT_EQ(s[0].physics.velocity, (std::array<double, 3>{0, 0, 0}));
}

TEST(InnerBlock, MotionKeysAndUnits) {
  const auto s = read(std::string(kLbm) + R"(
inner {
  gravity <0, 0, -1e-4>;
  sphere { id 7; position <5, 6, 5>; radius 2; material { density 2.5; } motion FREE; velocity <0.01,0,0>;
           angularVelocity <0,0,0.001>; }
  Sphere { ID 9; position L <30,20,12>; radius L 3; motion prescribed; povVisType 4; }
}
)");
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].physics.id, 7u);
  EXPECT_EQ(s[0].physics.position, (std::array<double, 3>{10, 12, 10}));  // plain values are / dx
  EXPECT_DOUBLE_EQ(s[0].physics.radius, 4);
  EXPECT_EQ(s[0].physics.motion, Motion::Free);
  EXPECT_DOUBLE_EQ(s[0].physics.density, 2.5);
  EXPECT_EQ(s[0].physics.gravity, (std::array<double, 3>{0, 0, -1e-4}));
  EXPECT_EQ(s[0].physics.velocity, (std::array<double, 3>{0.01, 0, 0}));
  EXPECT_EQ(s[0].physics.angular_velocity, (std::array<double, 3>{0, 0, 0.001}));
  EXPECT_EQ(s[0].vis_type, 0);
  EXPECT_EQ(s[1].physics.motion, Motion::Prescribed);
  EXPECT_EQ(s[1].vis_type, 4);
  EXPECT_TRUE(read(kLbm).empty());
}

TEST(InnerBlock, ErrorsNameThePlace) {
  const std::string l = kLbm;  // line 1
  EXPECT_EQ(error_of(l + "inner {\n sphere { id 1; position L <20,16,12>; radius L 3; colour red; }\n}"),
            "t.prm:3:52: unknown key 'colour' in sphere (id, position, radius, povvistype, motion, velocity, "
            "angularVelocity)");
  EXPECT_EQ(error_of(l + "inner {\n box { id 1; }\n}"),
            "t.prm:3:2: lbm-mini moves spheres only: unknown object 'box' in inner (sphere)");
  EXPECT_EQ(error_of(l + "inner { wind <1,0,0>; }"), "t.prm:2:9: unknown key 'wind' in inner (gravity)");
  EXPECT_EQ(error_of(l + "inner { sphere { position L <20,16,12>; radius L 3; } }"),
            "t.prm:2:9: sphere needs `id N;`");
  EXPECT_EQ(error_of(l + "inner { sphere { id 1; radius L 3; } }"),
            "t.prm:2:9: sphere needs `position <x,y,z>;` (its centre)");
  EXPECT_EQ(error_of(l + "inner { sphere { id 1; position L <20,16,12>; } }"),
            "t.prm:2:9: sphere needs `radius r;`");
  EXPECT_EQ(error_of(l + "inner { sphere { id 1; position L <20,16,12>; radius L 3; motion free; } }"),
            "t.prm:2:59: a free sphere needs its material's density: material { density D; }");
  EXPECT_EQ(error_of(l + "inner { sphere { id 1; position L <20,16,12>; radius L 3; motion spin; } }"),
            "t.prm:2:66: motion must be free or prescribed, got 'spin'");
  EXPECT_EQ(
      error_of(l + "inner { sphere { id 1; position L <20,16,12>; radius L 3; material { colour 1; } } }"),
      "t.prm:2:70: unknown key 'colour' in material (material, density)");
  EXPECT_NE(error_of(l + "inner { sphere { id 1; position L <2,16,12>; radius L 3; } }")
                .find("t.prm:2:9: sphere 1: must keep one cell from the walls along x"),
            std::string::npos);
  EXPECT_NE(error_of(l + "inner { sphere { id 1; position L <20,16,12>; radius L 0.5; } }")
                .find("radius must be at least 1 cell"),
            std::string::npos);
  EXPECT_NE(error_of(l + "inner { sphere { id 1; position L <10,16,12>; radius L 3; }\n"
                         "        sphere { id 1; position L <30,16,12>; radius L 3; } }")
                .find("t.prm:3:9: sphere id 1 is taken by the sphere at t.prm:2:9"),
            std::string::npos);
  EXPECT_NE(error_of(l + "inner { sphere { id 1; position L <10,16,12>; radius L 3; }\n"
                         "        sphere { id 2; position L <16,16,12>; radius L 3; } }")
                .find("overlaps"),
            std::string::npos);
  const auto id_error = [&](const std::string& id) {
    return error_of(l + "inner { sphere { id " + id + "; position L <20,16,12>; radius L 3; } }");
  };
  EXPECT_EQ(
      id_error("-1"),
      "t.prm:2:21: sphere id: an id is a whole number 0 .. 18446744073709551615 (2^64 - 1), found '-1'");
  EXPECT_EQ(
      id_error("2.5"),
      "t.prm:2:21: sphere id: an id is a whole number 0 .. 18446744073709551615 (2^64 - 1), found '2.5'");
  EXPECT_EQ(
      id_error("18446744073709551616"),
      "t.prm:2:21: sphere id: id '18446744073709551616' is beyond 2^64 - 1: an id is a whole number 0 .. "
      "18446744073709551615 (2^64 - 1)");
  EXPECT_NE(id_error("9007199254740992 * 2")
                .find("is computed beyond 2^53, where a number no longer holds every "
                      "whole number: write the id's decimal digits"),
            std::string::npos)
      << id_error("9007199254740992 * 2");
}

// Any uint64 is an id (a mesa_pd UID carries its rank in the top bits), read from its digits exactly:
// 2^53 and 2^53 + 1 are two spheres.
TEST(InnerBlock, IdsOverTheWholeUint64RangeAreReadExactly) {
  const std::string l = kLbm;
  const auto s = read(l +
                      "inner {\n"
                      "  sphere { id 9007199254740992; position L <8,16,12>; radius L 3; }\n"
                      "  sphere { id 9007199254740993; position L <20,16,12>; radius L 3; }\n"
                      "  sphere { id 18446744073709551615; position L <32,16,12>; radius L 3; }\n"
                      "}");
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].physics.id, 1ull << 53);
  EXPECT_EQ(s[1].physics.id, (1ull << 53) + 1);
  EXPECT_EQ(s[2].physics.id, ~0ull);
  EXPECT_NE(error_of(l + "inner {\n"
                         "  sphere { id 9223372036854775813; position L <8,16,12>; radius L 3; }\n"
                         "  sphere { id 9223372036854775813; position L <20,16,12>; radius L 3; }\n"
                         "}")
                .find("sphere id 9223372036854775813 is taken"),
            std::string::npos);
  EXPECT_EQ(read(l + "inner { sphere { id 2 * 3; position L <20,16,12>; radius L 3; } }")[0].physics.id, 6u)
      << "an expression below 2^53";
}

TEST(InnerBlock, ShippedSphereCaseParses) {
  const auto file = config::ParameterFile::load(std::string(LBM_SOLVER_CASES) + "/sphere.prm");
  const auto settings = lbm_mini::read_lbm_block(*file.root().find_block("lbm"));
  const auto s = lbm_mini::read_inner_blocks(file.root(), *config::find_domain(file), settings.params);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].physics.motion, Motion::Free);
  EXPECT_EQ(s[0].vis_type, 1);
}
