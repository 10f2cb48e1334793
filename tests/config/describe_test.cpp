// The `povstream check` summary: complete, in resolved units, aligned; it says what it assumed (the full
// extent of an axis without x/y/z), where resources were found and which blocks it did not check.
#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>

#include "povstream/config/povray_config.hpp"
#include "povstream/config/resources.hpp"
#include "test_support.hpp"

namespace povstream::config::test {
namespace {

const std::filesystem::path kFixtures = POVSTREAM_CONFIG_FIXTURES;

// What `povstream check` prints for a fixture: the domain from the file (else 50^3), resources looked up
// with `library` as POV-Ray's include path.
std::string describe_fixture(const std::string& name, const PovrayLibraryPath& library = {}) {
  const std::string path = (kFixtures / name).string();
  const auto f = ParameterFile::load(path);
  const Domain d = find_domain(f).value_or(cube(50));
  auto c = load_povray(f, d);
  check_resources(c, path, library);
  return describe(f, c, d);
}

bool has_line(const std::string& text, const std::string& line) {
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);)
    if (l == line) return true;
  return false;
}

TEST(Describe, DensFieldWithResolvedCells) {
  const std::string s = describe_fixture("densfield-velocity.prm");
  const std::string domain_at = (kFixtures / "densfield-velocity.prm").string() + ":4:11";
  EXPECT_TRUE(has_line(s, "  domain       60 x 40 x 30 cells, dx 1 (from `domain` at " + domain_at + ")"))
      << s;
  EXPECT_TRUE(has_line(s, "  blocks       lbm     line 3    (not checked: see below)")) << s;
  EXPECT_TRUE(has_line(s, "               povray  line 7")) << s;
  EXPECT_TRUE(has_line(s, "DensField 0 (line 8)")) << s;
  EXPECT_TRUE(has_line(s, "  field        FIELD_VELOCITY")) << s;
  EXPECT_TRUE(has_line(s, "  cells        <1,1,15> to <60,40,15>   60 x 40 x 1 = 2400 cells")) << s;
  EXPECT_EQ(s.find("not given"), std::string::npos) << s;
  EXPECT_TRUE(has_line(s, "  range        0..0.05")) << s;
  EXPECT_TRUE(has_line(s, "  precision    1 byte per voxel")) << s;
  EXPECT_TRUE(has_line(s, "  vis type     5")) << s;
  EXPECT_TRUE(has_line(s, "PovVisType 5 (line 20)")) << s;
  EXPECT_TRUE(has_line(s, "  texture      pigment{ rgbt 0.95 }")) << s;
  EXPECT_TRUE(has_line(s, "  macro        BlendedDensityInterior")) << s;
  EXPECT_TRUE(has_line(s, "  options      hollow, no_shadow")) << s;
  EXPECT_TRUE(has_line(s, "  Densities.dat  user file -> res/resource0.inc    line 28")) << s;
  EXPECT_TRUE(has_line(s, "    found: " + (kFixtures / "Densities.dat").string())) << s;
  EXPECT_EQ(s.find("warnings"), std::string::npos) << s;
  EXPECT_EQ(s.find(" \n"), std::string::npos) << "no trailing blanks:\n" << s;
}

// A camera following an object names the object's id with all its digits, whatever its size.
TEST(Describe, AFollowedObjectsIdKeepsItsDigits) {
  const auto f = ParameterFile::parse(
      "povray { camera { position L <1,2,3>; lookAt object18446744073709551615_position; } }", "c.prm");
  const Domain d = cube(50);
  const std::string s = describe(f, load_povray(f, d), d);
  EXPECT_NE(s.find("object18446744073709551615_position (follows object 18446744073709551615;"),
            std::string::npos)
      << s;
}

TEST(Describe, InterpolationAndTheLayersItShips) {
  const auto f = ParameterFile::parse(
      "povray {\n  DensField { field F; x L 2..5; interpolation 1; }\n  DensField { field F; z L 3..3; "
      "}\n}\n",
      "interp.prm");
  const std::string s = describe(f, load_povray(f, cube(8)), cube(8));
  EXPECT_TRUE(has_line(s, "  interpolate  1 (trilinear between cell centres)")) << s;
  EXPECT_TRUE(has_line(s,
                       "  shipped      <1,1,1> to <6,8,8> = 384 cells: 1 more cell layer around the box for "
                       "the interpolation, within the domain"))
      << s;
  EXPECT_TRUE(has_line(s, "  interpolate  0 (none: each cell's value fills the cell)")) << s;
  EXPECT_EQ(s.find("shipped", s.find("DensField 1")), std::string::npos)
      << "nothing more without interpolation";
}

TEST(Describe, AnAxisWithoutExtentSaysTheFullExtentWasUsed) {
  const std::string s = describe_fixture("densfield-density.prm");
  EXPECT_TRUE(has_line(s, "  cells        <10,10,1> to <40,25,50>   31 x 16 x 50 = 24800 cells")) << s;
  EXPECT_TRUE(has_line(s, "  not given    z: the full extent of the domain is used")) << s;
  const auto f = ParameterFile::parse("povray { DensField { field F; y L 2..3; } }", "w.prm");
  const std::string all = describe(f, load_povray(f, cube(4)), cube(4));
  EXPECT_TRUE(has_line(all, "  not given    x, z: the full extent of the domain is used")) << all;
}

TEST(Describe, CameraLightsAndResources) {
  const std::string s = describe_fixture("povray-block.prm");
  EXPECT_TRUE(has_line(s, "  spacing      20 (every 20 time steps)")) << s;
  EXPECT_TRUE(has_line(s, "  filename     /scratch/run1/pov")) << s;
  EXPECT_TRUE(has_line(s, "  queue        drop, 256 MB per rank, close timeout 10 s")) << s;
  EXPECT_TRUE(has_line(s, "camera 0 (line 11) -> Cam0.pov")) << s;
  EXPECT_TRUE(has_line(s, "  position     <-30,-20,60>")) << s;
  EXPECT_TRUE(has_line(s, "  lookAt       <30,20,15>")) << s;
  EXPECT_TRUE(has_line(s, "  sky          <0,0,1>")) << s;
  EXPECT_TRUE(has_line(s, "  angle        40 degrees")) << s;
  EXPECT_TRUE(has_line(s, "  pointlight   at <-30,-20,60>, rgb <1,0.9,0.8>")) << s;
  EXPECT_TRUE(
      has_line(s,
               "  arealight    at <10,2,45>, axes <20,0,0> and <0,0,20>, 3 x 2 samples, fade distance 100, "
               "fade power 2, rgb <1,1,1>"))
      << s;
  EXPECT_TRUE(has_line(s, "  \"textures.inc\"       POV-Ray standard include          line 33")) << s;
  EXPECT_TRUE(
      has_line(s, "    not looked up: no povray.ini found, so POV-Ray's include path is not known here"))
      << s;
  EXPECT_TRUE(has_line(s, "  resources/Woods.inc  user file -> res/resource0.inc    line 36")) << s;
  EXPECT_TRUE(has_line(s, "    found: " + (kFixtures / "resources/Woods.inc").string())) << s;
}

TEST(Describe, CellField) {
  const std::string w = describe_fixture("cellfield.prm");
  EXPECT_TRUE(has_line(w, "CellField 0 (line 3)")) << w;
  EXPECT_TRUE(has_line(w, "  flag field   FLAG_FIELD")) << w;
  EXPECT_TRUE(has_line(w, "  cells        <1,1,1> to <50,50,4>   50 x 50 x 4 = 10000 cells")) << w;
  EXPECT_TRUE(has_line(w, "  merge        on (cells merged into large boxes)")) << w;
  EXPECT_TRUE(
      has_line(w, "  flag 0       value 1: cells whose flags contain these bits, vis type 8 (line 8)"))
      << w;
  EXPECT_TRUE(has_line(
      w, "  flag 1       value 4: cells whose flags contain these bits, vis type 9, wireframe (line 12)"))
      << w;
  EXPECT_EQ(w.find("warnings\n"), std::string::npos) << w;
  EXPECT_NE(w.find("(none)       no Cam<N>.pov will be written"), std::string::npos) << w;
  EXPECT_EQ(w.find("not checked"), std::string::npos) << w;
}

// A u8 flag field cannot hold the bit of 256: check says which flag field types carry each value. A name
// is the solver's at run time, with the built-in value as the fallback.
TEST(Describe, CellFieldSaysWhichFlagFieldTypesCarryAValue) {
  const auto f = ParameterFile::parse(
      "povray {\n  CellField { flag { value SOLID; } flag { value 255; } flag { value 65536; } flag { value "
      "NoSlipWall; } }\n}\n",
      "t.prm");
  const std::string w = describe(f, load_povray(f, cube(4)), cube(4));
  EXPECT_TRUE(
      has_line(w,
               "  flag 0       value SOLID: resolved from the solver's names for the flags of FLAG_FIELD "
               "at run time (povstream_name_flag), falling back to the built-in value 256 (needs a u16 "
               "or u32 flag field) if the solver names none: cells whose flags contain these bits, vis "
               "type (default grey) (line 2)"))
      << w;
  EXPECT_TRUE(has_line(
      w, "  flag 1       value 255: cells whose flags contain these bits, vis type (default grey) (line 2)"))
      << w;
  EXPECT_TRUE(has_line(w,
                       "  flag 2       value 65536 (needs a u32 flag field): cells whose flags contain these "
                       "bits, vis type (default grey) (line 2)"))
      << w;
  EXPECT_TRUE(has_line(w,
                       "  flag 3       value NoSlipWall: resolved from the solver's names for the flags of "
                       "FLAG_FIELD at run time (povstream_name_flag), falling back to no built-in value (an "
                       "error) if the solver names none: cells whose flags contain these bits, vis type "
                       "(default grey) (line 2)"))
      << w;
}

TEST(Describe, WarningsAndBlocksItDoesNotCheck) {
  const auto pov = ParameterFile::parse("povray {\n  spacing 2;\n  spacing 3;\n}\n", "w.prm");
  const std::string w = describe(pov, load_povray(pov, cube(50)), cube(50));
  EXPECT_NE(w.find("warnings\n  w.prm:3:3: warning: 'spacing' is given twice"), std::string::npos) << w;
  const std::string f = describe_fixture("freesurface.prm");
  EXPECT_TRUE(has_line(f, "  blocks       povray       line 3")) << f;
  EXPECT_TRUE(has_line(f, "               freesurface  line 19")) << f;
  EXPECT_TRUE(has_line(f, "  photons      target, reflection, refraction")) << f;
  EXPECT_FALSE(has_line(f, "not checked")) << f;
}

// The freesurface block (Listing 12) is povstream's: `check` lists it with its mode.
TEST(Describe, FreeSurfaceBlockWithItsMode) {
  const std::string f = describe_fixture("freesurface.prm");
  EXPECT_TRUE(has_line(f, "freesurface (line 19)")) << f;
  EXPECT_TRUE(has_line(f,
                       "  mode         mesh: one welded triangle mesh where the fill level crosses 0.5 "
                       "(smoothsurface), per frame dat/FreeSurface_<frame>.inc"))
      << f;
  EXPECT_TRUE(has_line(f, "  vis type     2")) << f;
  EXPECT_TRUE(has_line(f, "  digits       (default: the mesher's)")) << f;
  const auto d = ParameterFile::parse("povray { }\nfreesurface { smoothsurface 0.5; digits 3; }\n", "d.prm");
  EXPECT_TRUE(has_line(describe(d, load_povray(d, cube(50)), cube(50)),
                       "  digits       3 decimals of the mesh's coordinates and normals"));
  const auto pov = ParameterFile::parse("povray { }\nFreeSurface { }\n", "g.prm");
  const std::string g = describe(pov, load_povray(pov, cube(50)), cube(50));
  EXPECT_NE(
      g.find("  mode         glyphs: surface points (fill level 0.5) with their normals as small cones"),
      std::string::npos)
      << g;
  EXPECT_NE(g.find("  vis type     (default: a light blue texture)"), std::string::npos) << g;
}

TEST(Describe, AnAppendedResourceKeepsItsColumns) {
  const std::string s = describe_fixture("densfields.prm");
  EXPECT_TRUE(has_line(s, "  isosurface.inc  user file -> res/resource0.inc, appended  line 17")) << s;
}

// lbm-mini's block is the one solver block the project ships: the summary names the command that checks it.
TEST(Describe, TheLbmBlockNamesLbmMiniCheck) {
  const std::string path = (kFixtures / "povray-block.prm").string();
  const std::string s = describe_fixture("povray-block.prm");
  EXPECT_TRUE(
      has_line(s, "  block `lbm` at " + path +
                      ":3:1: not checked by povstream check (the solver's own block; `lbm-mini --check " +
                      path + "` checks it)"))
      << s;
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
