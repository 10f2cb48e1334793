// The `lbm { }` block of lbm-mini's parameter file -> povstream::lbm::Params (no MPI needed).
#include "lbm_block.hpp"

#include <gtest/gtest.h>

#include "povstream/config/parameter_file.hpp"

using namespace povstream;
using K = lbm::FaceCondition::Kind;

namespace {

lbm_mini::RunSettings read(const std::string& text) {
  const auto file = config::ParameterFile::parse(text, "t.prm");
  const auto* b = file.root().find_block("lbm");
  if (!b) throw std::runtime_error("no lbm block");
  return lbm_mini::read_lbm_block(*b);
}

std::string error_of(const std::string& text) {
  try {
    read(text);
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST(LbmBlock, ReadsEveryKey) {
  const auto r = read(R"(
lbm {
  domain <50,40,30>;
  timesteps 3000;
  collision bgk;
  viscosity 0.1;
  magic 0.25;
  force <0, 1e-6, -2e-6>;
  periodic <0,0,1>;
  boundary { xmin noslip; xmax outflow 1.01; ymin velocity <0,0.01,0>; ymax outflow; zmin periodic; }
  obstacle { min <20,20,15>; max <30,30,'domainZ'-15>; }
  obstacle { min <1,1,1>; max <2,2,2>; }
  checkEvery 50;
  maxVelocity 0.2;
  initialDensity 1.0;
  initialVelocity <0,0.005,0>;
  dx 0.01;
}
)");
  const auto& p = r.params;
  EXPECT_EQ(p.domain, (std::array<int, 3>{50, 40, 30}));
  EXPECT_EQ(r.timesteps, 3000);
  EXPECT_EQ(p.collision, lbm::Collision::BGK);
  EXPECT_DOUBLE_EQ(p.tau, 0.8);
  EXPECT_DOUBLE_EQ(p.magic, 0.25);
  EXPECT_DOUBLE_EQ(p.force[1], 1e-6);
  EXPECT_DOUBLE_EQ(p.force[2], -2e-6);
  EXPECT_EQ(p.periodic, (std::array<bool, 3>{false, false, true}));
  EXPECT_EQ(p.faces[lbm::XMin].kind, K::NoSlip);
  EXPECT_EQ(p.faces[lbm::XMax].kind, K::Outflow);
  EXPECT_DOUBLE_EQ(p.faces[lbm::XMax].density, 1.01);
  EXPECT_EQ(p.faces[lbm::YMin].kind, K::Velocity);
  EXPECT_DOUBLE_EQ(p.faces[lbm::YMin].velocity[1], 0.01);
  EXPECT_EQ(p.faces[lbm::YMax].kind, K::Outflow);
  EXPECT_DOUBLE_EQ(p.faces[lbm::YMax].density, 1.0);
  EXPECT_EQ(p.faces[lbm::ZMin].kind, K::Periodic);
  ASSERT_EQ(p.obstacles.size(), 2u);
  EXPECT_EQ(p.obstacles[0].lo, (std::array<int, 3>{20, 20, 15}));
  EXPECT_EQ(p.obstacles[0].hi, (std::array<int, 3>{30, 30, 15}));
  EXPECT_EQ(r.check_every, 50);
  EXPECT_EQ(r.progress_every, 50);  // defaults to checkEvery
  EXPECT_DOUBLE_EQ(p.max_velocity, 0.2);
  EXPECT_DOUBLE_EQ(p.initial_velocity[1], 0.005);
}

TEST(LbmBlock, Defaults) {
  const auto r = read("lbm { domain <8,9,10>; }");
  EXPECT_EQ(r.params.collision, lbm::Collision::TRT);
  EXPECT_DOUBLE_EQ(r.params.tau, 0.8);
  EXPECT_DOUBLE_EQ(r.params.magic, 3.0 / 16.0);
  EXPECT_EQ(r.timesteps, 1000);
  EXPECT_EQ(r.check_every, 100);
  for (const auto& f : r.params.faces) EXPECT_EQ(f.kind, K::NoSlip);
}

TEST(LbmBlock, ErrorsNameThePlace) {
  EXPECT_EQ(error_of("lbm { timesteps 3; }"), "t.prm:1:1: block 'lbm' needs `domain <X,Y,Z>;` (cells)");
  EXPECT_EQ(error_of("lbm {\n domain <8,8,8>;\n tua 1;\n}"), "t.prm:3:2: unknown key 'tua' in block 'lbm'");
  EXPECT_NE(error_of("lbm { domain <8,8,8>; tau 0.8; viscosity 0.1; }").find("either tau or viscosity"),
            std::string::npos);
  EXPECT_NE(error_of("lbm { domain <8,8,8>; tau 0.5; }").find("tau must be > 0.5"), std::string::npos);
  EXPECT_NE(error_of("lbm { domain <8,8.5,8>; }").find("whole number"), std::string::npos);
  EXPECT_NE(error_of("lbm { domain <8,8,8>; collision mrt; }").find("trt or bgk"), std::string::npos);
  EXPECT_NE(
      error_of("lbm { domain <8,8,8>; boundary { xmin slip; } }").find("t.prm:1:39: unknown boundary 'slip'"),
      std::string::npos);
  EXPECT_NE(error_of("lbm { domain <8,8,8>; boundary { top noslip; } }").find("unknown face 'top'"),
            std::string::npos);
  EXPECT_NE(error_of("lbm { domain <8,8,8>; boundary { xmin velocity; } }").find("needs the wall velocity"),
            std::string::npos);
  EXPECT_NE(
      error_of("lbm { domain <8,8,8>; periodic <1,0,0>; boundary { xmin noslip; } }").find("periodic axis"),
      std::string::npos);
  EXPECT_NE(error_of("lbm { domain <8,8,8>; boundary { xmin periodic; } }").find("its axis is not"),
            std::string::npos);
  EXPECT_NE(error_of("lbm { domain <8,8,8>; obstacle { min <1,1,1>; max <9,2,2>; } }").find("inside 1..8"),
            std::string::npos);
  EXPECT_NE(error_of("lbm { domain <8,8,8>; obstacle { min <1,1,1>; } }").find("needs `min"),
            std::string::npos);
  EXPECT_NE(error_of("lbm { domain <8,8,8>; periodic <2,0,0>; }").find("0 or 1"), std::string::npos);
  EXPECT_NE(error_of("lbm { domain <8,8,8>; checkEvery 0; }").find("checkEvery must be >= 1"),
            std::string::npos);
  EXPECT_NE(error_of("lbm { domain <8,8,8>; walls { } }").find("unknown block 'walls'"), std::string::npos);
}

TEST(LbmBlock, ShippedCasesParse) {
  for (const char* name : {"canal.prm", "poiseuille.prm"}) {
    const auto file = config::ParameterFile::load(std::string(LBM_SOLVER_CASES) + "/" + name);
    ASSERT_NE(file.root().find_block("lbm"), nullptr) << name;
    EXPECT_NO_THROW(lbm_mini::read_lbm_block(*file.root().find_block("lbm"))) << name;
  }
  const auto canal = config::ParameterFile::load(std::string(LBM_SOLVER_CASES) + "/canal.prm");
  const auto r = lbm_mini::read_lbm_block(*canal.root().find_block("lbm"));
  EXPECT_EQ(r.params.domain, (std::array<int, 3>{50, 50, 50}));
  EXPECT_EQ(r.params.faces[lbm::YMin].kind, K::Velocity);
  EXPECT_DOUBLE_EQ(r.params.faces[lbm::YMin].velocity[1], 0.01);
  EXPECT_EQ(r.params.faces[lbm::YMax].kind, K::Outflow);
}

namespace {

TEST(LbmBlock, PorousMediumIsSeededAndCoversItsFraction) {
  const std::string text =
      "lbm { domain <40,40,10>; porous { solid 0.4; radius 2..4; seed 7; min <1,5,1>; max <40,35,10>; } }";
  const auto a = read(text), b = read(text);
  ASSERT_FALSE(a.params.spheres.empty());
  ASSERT_EQ(a.params.spheres.size(), b.params.spheres.size());
  for (std::size_t i = 0; i < a.params.spheres.size(); ++i) {
    EXPECT_EQ(a.params.spheres[i].center, b.params.spheres[i].center);
    EXPECT_EQ(a.params.spheres[i].radius, b.params.spheres[i].radius);
    EXPECT_GE(a.params.spheres[i].radius, 2);
    EXPECT_LE(a.params.spheres[i].radius, 4);
    EXPECT_EQ(a.params.spheres[i].within.lo, (std::array<int, 3>{1, 5, 1}));
  }
  // The covered fraction of the region, counted as the solver rasterizes (cell centres in a sphere).
  std::vector<unsigned char> solid(40 * 31 * 10, 0);
  for (const auto& s : a.params.spheres)
    for (int z = 1; z <= 10; ++z)
      for (int y = 5; y <= 35; ++y)
        for (int x = 1; x <= 40; ++x) {
          const double dx = x - 0.5 - s.center[0], dy = y - 0.5 - s.center[1], dz = z - 0.5 - s.center[2];
          if (dx * dx + dy * dy + dz * dz <= s.radius * s.radius)
            solid[((z - 1) * 31 + (y - 5)) * 40 + (x - 1)] = 1;
        }
  double covered = 0;
  for (auto c : solid) covered += c;
  covered /= double(solid.size());
  EXPECT_GE(covered, 0.4);
  EXPECT_LT(covered, 0.43);
  const auto other = read("lbm { domain <40,40,10>; porous { solid 0.4; radius 2..4; seed 8; } }");
  EXPECT_NE(other.params.spheres[0].center, a.params.spheres[0].center);
  EXPECT_NE(error_of("lbm { domain <8,8,8>; porous { solid 1.5; } }").find("porous solid: a fraction"),
            std::string::npos);
  EXPECT_NE(error_of("lbm { domain <8,8,8>; porous { radius 0.1; } }").find("porous radius"),
            std::string::npos);
  EXPECT_NE(error_of("lbm { domain <8,8,8>; porous { max <9,8,8>; } }").find("inside 1..8 along x"),
            std::string::npos);
  EXPECT_NE(error_of("lbm { domain <8,8,8>; porous { sold 0.4; } }").find("unknown key 'sold' in porous"),
            std::string::npos);
}

TEST(LbmBlock, CellFieldCasesParse) {
  for (const char* name : {"porous.prm", "obstacles.prm"}) {
    const auto file = config::ParameterFile::load(std::string(LBM_SOLVER_CASES) + "/" + name);
    EXPECT_NO_THROW(lbm_mini::read_lbm_block(*file.root().find_block("lbm"))) << name;
  }
}

}  // namespace

TEST(LbmBlock, FreeSurfaceKeys) {
  const auto r = read(
      "lbm { domain <16,8,12>; tau 0.6; gravity <0,0,-1e-4>; gasDensity 1.01; fillThreshold 0.01;\n"
      "  liquid { min <1,1,1>; max <6,8,10>; }\n  liquid { min <10,1,1>; max <16,8,3>; }\n  periodic "
      "<0,1,0>; }");
  ASSERT_TRUE(r.free_surface.has_value());
  const auto& fs = *r.free_surface;
  EXPECT_EQ(fs.domain, (std::array<int, 3>{16, 8, 12}));
  EXPECT_DOUBLE_EQ(fs.tau, 0.6);
  EXPECT_DOUBLE_EQ(fs.gravity[2], -1e-4);
  EXPECT_DOUBLE_EQ(fs.gas_density, 1.01);
  EXPECT_DOUBLE_EQ(fs.threshold, 0.01);
  ASSERT_EQ(fs.liquid.size(), 2u);
  EXPECT_EQ(fs.liquid[1].lo, (std::array<int, 3>{10, 1, 1}));
  EXPECT_EQ(fs.liquid[1].hi, (std::array<int, 3>{16, 8, 3}));
  EXPECT_TRUE(fs.periodic[1]);
  EXPECT_FALSE(read("lbm { domain <8,8,8>; }").free_surface.has_value());
}

TEST(LbmBlock, FreeSurfaceErrorsNameThePlace) {
  EXPECT_EQ(error_of("lbm { domain <8,8,8>;\n  liquid { min <1,1,1>; max <4,4,4>; depth 3; } }"),
            "t.prm:2:38: unknown key 'depth' in liquid (min, max)");
  EXPECT_EQ(error_of("lbm { domain <8,8,8>;\n  liquid { min <1,1,1>; max <9,4,4>; } }"),
            "t.prm:2:16: liquid: min..max must be non-empty and inside 1..8 along x");
  EXPECT_EQ(error_of("lbm { domain <8,8,8>;\n  liquid { max <4,4,4>; } }"),
            "t.prm:2:3: liquid needs `min <x,y,z>;` and `max <x,y,z>;` (cells, inclusive)");
  EXPECT_EQ(
      error_of("lbm { domain <8,8,8>;\n  gravity <0,0,-1e-4>; }"),
      "t.prm:2:3: 'gravity' belongs to a free-surface run: add a `liquid { min <..>; max <..>; }` block");
  EXPECT_EQ(error_of("lbm { domain <8,8,8>; liquid { min <1,1,1>; max <4,4,4>; }\n  force <0,0,-1e-5>; }"),
            "t.prm:2:3: a free-surface run (liquid { }) takes `gravity` (an acceleration), not `force`");
  EXPECT_NE(error_of("lbm { domain <8,8,8>; liquid { min <1,1,1>; max <4,4,4>; }\n"
                     "  boundary { ymax outflow; } }")
                .find("no-slip walls only; face ymax is not noslip"),
            std::string::npos);
  EXPECT_NE(error_of("lbm { domain <8,8,8>; liquid { min <1,1,1>; max <4,4,4>; }\n"
                     "  obstacle { min <6,6,6>; max <7,7,7>; } }")
                .find("takes no obstacle"),
            std::string::npos);
  EXPECT_EQ(error_of("lbm { domain <8,8,8>; liquid { min <1,1,1>; max <4,4,4>; }\n  gravity <0,0,-0.5>; }"),
            "t.prm:2:11: gravity: each component finite and at most 0.01 (lattice units)");
  EXPECT_EQ(error_of("lbm { domain <8,8,8>; liquid { min <1,1,1>; max <4,4,4>; }\n  gasDensity 0; }"),
            "t.prm:2:14: gasDensity must be > 0");
}

TEST(LbmBlock, DamCaseParses) {
  const auto file = config::ParameterFile::load(std::string(LBM_SOLVER_CASES) + "/dam.prm");
  const auto r = lbm_mini::read_lbm_block(*file.root().find_block("lbm"));
  ASSERT_TRUE(r.free_surface.has_value());
  EXPECT_EQ(r.free_surface->domain, (std::array<int, 3>{64, 32, 48}));
  EXPECT_LT(r.free_surface->gravity[2], 0);
}
