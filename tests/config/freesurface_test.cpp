// The freesurface block (report Listing 12): typed, case-insensitive, errors at file:line:column.
#include <gtest/gtest.h>

#include <filesystem>

#include "povstream/config/povray_config.hpp"
#include "test_support.hpp"

namespace povstream::config::test {
namespace {

const std::filesystem::path kFixtures = POVSTREAM_CONFIG_FIXTURES;

TEST(FreeSurface, Listing12SelectsTheMeshAtItsLevel) {
  const auto c =
      load_povray(ParameterFile::load((kFixtures / "listing12-freesurface.prm").string()), cube(50));
  ASSERT_TRUE(c.freesurface.has_value());
  EXPECT_EQ(c.freesurface->povvistype, 2);
  ASSERT_TRUE(c.freesurface->smoothsurface.has_value());
  EXPECT_EQ(*c.freesurface->smoothsurface, 0.5);
  EXPECT_FALSE(c.freesurface->glyphs());
  EXPECT_EQ(c.freesurface->where.line, 18);
  EXPECT_TRUE(c.warnings.empty());
}

TEST(FreeSurface, AbsentBlockMeansNoSurfaceAndCaseDoesNotMatter) {
  EXPECT_FALSE(load("povray { }").freesurface.has_value());
  const auto c =
      load("povray { PovVisType { id 7; texture T; } }\nFREE_SURFACE { PovVisType 7; SmoothSurface 0.25; }");
  ASSERT_TRUE(c.freesurface.has_value());
  EXPECT_EQ(c.freesurface->povvistype, 7);
  EXPECT_EQ(c.freesurface->iso(), 0.25);
}

TEST(FreeSurface, WithoutSmoothsurfaceItIsGlyphModeAtHalf) {
  const auto c = load("povray { }\nfreesurface { }");
  ASSERT_TRUE(c.freesurface.has_value());
  EXPECT_TRUE(c.freesurface->glyphs());
  EXPECT_EQ(c.freesurface->iso(), 0.5);
  EXPECT_FALSE(c.freesurface->povvistype.has_value());
}

TEST(FreeSurface, DigitsSetTheMeshDecimals) {
  EXPECT_FALSE(load("povray { }\nfreesurface { smoothsurface 0.5; }").freesurface->digits.has_value());
  const auto c = load("povray { }\nfreesurface { smoothsurface 0.5; Digits 3; }");
  EXPECT_EQ(c.freesurface->digits, 3);
  EXPECT_TRUE(c.warnings.empty());
  auto e = load_error("povray { }\nfreesurface {\n  digits 0;\n}");
  EXPECT_EQ(at(e), "3:10");
  EXPECT_EQ(e.message(),
            "in 'digits': expected 1 to 9 decimals for the mesh's coordinates (cells) and normals, found '0'");
  e = load_error("povray { }\nfreesurface { digits 10; }");
  EXPECT_EQ(e.where().line, 2);
}

TEST(FreeSurface, SimplifyIsADistanceForTheMeshOnly) {
  EXPECT_EQ(load("povray { }\nfreesurface { smoothsurface 0.5; }").freesurface->simplify, 0);
  EXPECT_EQ(load("povray { }\nfreesurface { smoothsurface 0.5; simplify 0.1; }").freesurface->simplify, 0.1);
  auto e = load_error("povray { }\nfreesurface { smoothsurface 0.5; simplify -1; }");
  EXPECT_EQ(e.where().line, 2);
  EXPECT_NE(e.message().find("a distance in cells >= 0"), std::string::npos) << e.message();
  e = load_error("povray { }\nfreesurface { simplify 0.1; }");
  EXPECT_NE(e.message().find("glyph mode has no mesh to simplify"), std::string::npos) << e.message();
}

TEST(FreeSurface, ErrorsNameThePlace) {
  auto e = load_error("povray { }\nfreesurface {\n  smoothsurface 1.5;\n}");
  EXPECT_EQ(at(e), "3:17");
  EXPECT_EQ(e.message(),
            "in 'smoothsurface': expected a fill level strictly between 0 and 1 (e.g. 0.5), found '1.5'");
  e = load_error("povray { }\nfreesurface { smoothsurface 0; }");
  EXPECT_EQ(at(e), "2:29");
  e = load_error("povray { }\nfreesurface {\n  smothsurface 0.5;\n}");
  EXPECT_EQ(at(e), "3:3");
  EXPECT_EQ(e.message(), "unknown key 'smothsurface' in freesurface; did you mean 'smoothsurface'?");
  e = load_error("povray { }\nfreesurface {\n  povvistype 3;\n}");
  EXPECT_EQ(at(e), "3:14");
  EXPECT_EQ(e.message(), "povvistype 3 is not defined by any PovVisType block (none defined)");
  e = load_error("povray { }\nfreesurface { }\nfreesurface { }");
  EXPECT_EQ(at(e), "3:1");
  EXPECT_NE(e.message().find("second 'freesurface' block (the first is at line 2)"), std::string::npos);
  e = load_error("povray { }\nfreesurface { smoothsurface abc; }");
  EXPECT_EQ(e.where().line, 2);
}

}  // namespace
}  // namespace povstream::config::test
