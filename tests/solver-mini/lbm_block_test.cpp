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
