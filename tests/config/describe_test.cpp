// The `povstream check` summary: complete, in resolved units, aligned.
#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>

#include "povstream/config/povray_config.hpp"
#include "test_support.hpp"

namespace povstream::config::test {
namespace {

const std::filesystem::path kListings = std::filesystem::path(POVSTREAM_SHARED_DIR) / "seed" / "listings";

std::string describe_listing(const std::string& name) {
  const auto f = ParameterFile::load((kListings / name).string());
  return describe(f, load_povray(f, cube(50)), cube(50));
}

bool has_line(const std::string& text, const std::string& line) {
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);)
    if (l == line) return true;
  return false;
}

TEST(Describe, DensFieldWithResolvedCells) {
  const std::string s = describe_listing("listing04-densfield-velocity.prm");
  EXPECT_TRUE(has_line(s, "  domain       50 x 50 x 50 cells, dx 1")) << s;
  EXPECT_TRUE(has_line(s, "  blocks       povray  line 2")) << s;
  EXPECT_TRUE(has_line(s, "DensField 0 (line 3)")) << s;
  EXPECT_TRUE(has_line(s, "  field        FIELD_VELOCITY")) << s;
  EXPECT_TRUE(has_line(s, "  cells        <1,1,25> to <50,50,25>   50 x 50 x 1 = 2500 cells")) << s;
  EXPECT_TRUE(has_line(s, "  range        0..0.017")) << s;
  EXPECT_TRUE(has_line(s, "  precision    1 byte per voxel")) << s;
  EXPECT_TRUE(has_line(s, "  vis type     5")) << s;
  EXPECT_TRUE(has_line(s, "PovVisType 5 (line 15)")) << s;
  EXPECT_TRUE(has_line(s, "  texture      pigment{ rgbt 0.9 }")) << s;
  EXPECT_TRUE(has_line(s, "  macro        BlendedDensityInterior")) << s;
  EXPECT_TRUE(has_line(s, "  options      hollow, no_shadow")) << s;
  EXPECT_TRUE(has_line(s, "  Densities.dat  user file -> res/resource0.inc    line 23")) << s;
  EXPECT_EQ(s.find("warnings"), std::string::npos) << s;
  EXPECT_EQ(s.find(" \n"), std::string::npos) << "no trailing blanks:\n" << s;
}

TEST(Describe, CameraLightsAndResources) {
  const std::string s = describe_listing("listing01-povray-block.prm");
  EXPECT_TRUE(has_line(s, "  spacing      10 (every 10 time steps)")) << s;
  EXPECT_TRUE(has_line(s, "  filename     /simdata/povray")) << s;
  EXPECT_TRUE(has_line(s, "  queue        drop, 256 MB per rank, close timeout 10 s")) << s;
  EXPECT_TRUE(has_line(s, "camera 0 (line 6) -> Cam0.pov")) << s;
  EXPECT_TRUE(has_line(s, "  position     <-25,-25,75>")) << s;
  EXPECT_TRUE(has_line(s, "  lookAt       <25,25,25>")) << s;
  EXPECT_TRUE(has_line(s, "  pointlight   at <-25,-25,75>, rgb <1,1,1>")) << s;
  EXPECT_TRUE(
      has_line(s,
               "  arealight    at <10,1,40>, axes <15,0,0> and <0,0,15>, 1 x 1 samples, fade distance 120, "
               "fade power 1, rgb <1,1,1>"))
      << s;
  EXPECT_TRUE(
      has_line(s, "  \"textures.inc\"                          POV-Ray standard include          line 27"))
      << s;
  EXPECT_TRUE(
      has_line(s, "  examples/povray/resources/Textures.dat  user file -> res/resource0.inc    line 30"))
      << s;
}

TEST(Describe, WarningsAndSolverBlocks) {
  const std::string w = describe_listing("listing10-cellfield.prm");
  EXPECT_NE(w.find("warnings\n  "), std::string::npos) << w;
  EXPECT_NE(w.find("warning: CellField output is not implemented yet; ignored"), std::string::npos) << w;
  EXPECT_NE(w.find("(none)       no Cam<N>.pov will be written"), std::string::npos) << w;
  const std::string f = describe_listing("listing12-freesurface.prm");
  EXPECT_TRUE(has_line(f, "  blocks       povray       line 3")) << f;
  EXPECT_TRUE(has_line(f, "               freesurface  line 18   (not povray: left to the solver)")) << f;
  EXPECT_TRUE(has_line(f, "  photons      target, reflection, refraction")) << f;
}

TEST(Describe, MultiLineInlineTextStaysInTheValueColumn) {
  const auto f =
      ParameterFile::parse("povray { PovVisType { id 1; texture pigment{\n  rgbt 0.9\n}; } }", "m.prm");
  const std::string s = describe(f, load_povray(f, cube(8)), cube(8));
  EXPECT_NE(s.find("  texture      pigment{\n                 rgbt 0.9\n               }\n"),
            std::string::npos)
      << s;
}

}  // namespace
}  // namespace povstream::config::test
