// The VectorField block: its box and sample lattice, glyphs and streamline seeds, defaults, and errors at
// file:line:column.
#include <gtest/gtest.h>

#include <cmath>

#include "povstream/config/povray_config.hpp"
#include "test_support.hpp"

namespace povstream::config::test {
namespace {

std::string pov(const std::string& body) {
  return "povray {\n" + body + "\n}\n";
}

TEST(VectorField, DefaultsAreGlyphsOverTheWholeDomainEveryCell) {
  const auto c = load(pov("VectorField { field FIELD_VELOCITY; }"));
  ASSERT_EQ(c.vectorfields.size(), 1u);
  const auto& v = c.vectorfields[0];
  EXPECT_EQ(v.field, "FIELD_VELOCITY");
  EXPECT_EQ(v.box.str(), "<1,1,1> to <50,50,50>");
  EXPECT_EQ(v.stride, 1);
  ASSERT_TRUE(v.glyphs.has_value());
  EXPECT_FALSE(v.streamlines.has_value());
  EXPECT_EQ(v.glyphs->scale, 1.0);  // stride / fmax with the default range 0..1
  EXPECT_EQ(v.glyphs->radius, 0.25);
  EXPECT_EQ(c.fields().count("FIELD_VELOCITY"), 1u);
  EXPECT_EQ(v.where.line, 2);
}

TEST(VectorField, StrideMakesTheSampleLatticeFromTheBoxsFirstCell) {
  const auto c =
      load(pov("VectorField { field FIELD_VELOCITY; x L 3..12; y L 1..1; z L 10..20; stride 4; }"));
  const auto& v = c.vectorfields[0];
  EXPECT_EQ(v.samples(), (std::array<int, 3>{3, 1, 3}));  // x: 3, 7, 11; y: 1; z: 10, 14, 18
  EXPECT_EQ(v.sample_box().str(), "<1,1,1> to <3,1,3>");
  EXPECT_EQ(v.cell_of_sample(0, 3), 11);
  EXPECT_EQ(v.cell_of_sample(2, 2), 14);
  // A rank's block of cells x 5..9, z 14..30 holds sample 2 in x (cell 7) and 2..3 in z (14, 18).
  const CellBox in = v.samples_in(CellBox{{5, 1, 14}, {9, 50, 30}});
  EXPECT_EQ(in.str(), "<2,1,2> to <2,1,3>");
  // A block between two samples holds none.
  EXPECT_TRUE(v.samples_in(CellBox{{4, 1, 1}, {6, 50, 50}}).empty());
  EXPECT_EQ(v.glyphs->scale, 4.0);
  EXPECT_EQ(v.glyphs->radius, 1.0);
}

TEST(VectorField, SeedsFromLinesPlanesAndPoints) {
  const auto c = load(pov(R"(VectorField {
  field FIELD_VELOCITY;
  range 0..0.02;
  streamlines {
    line { from L <2,2,25>; to L <2,12,25>; count 6; }
    plane { from L <1,5,10>; to L <1,15,30>; count <3,2>; }
    point { at L <25,10,25>; }
    step 0.25; length 80; radius 0.5; stop 1e-5; direction forward;
  }
})"));
  const auto& v = c.vectorfields[0];
  EXPECT_FALSE(v.glyphs.has_value());  // streamlines alone: no glyphs unless asked for
  ASSERT_TRUE(v.streamlines.has_value());
  const auto& l = *v.streamlines;
  ASSERT_EQ(l.seeds.size(), 6u + 6u + 1u);
  EXPECT_EQ(l.seeds[0], (Vec3{2, 2, 25}));
  EXPECT_EQ(l.seeds[5], (Vec3{2, 12, 25}));
  EXPECT_EQ(l.seeds[1], (Vec3{2, 4, 25}));
  // The plane x = 1: 3 points along y (5, 10, 15), 2 along z (10, 30), y fastest.
  EXPECT_EQ(l.seeds[6], (Vec3{1, 5, 10}));
  EXPECT_EQ(l.seeds[7], (Vec3{1, 10, 10}));
  EXPECT_EQ(l.seeds[9], (Vec3{1, 5, 30}));
  EXPECT_EQ(l.seeds[12], (Vec3{25, 10, 25}));
  EXPECT_EQ(l.step, 0.25);
  EXPECT_EQ(l.length, 80);
  EXPECT_EQ(l.radius, 0.5);
  EXPECT_EQ(l.stop, 1e-5);
  EXPECT_EQ(l.direction, VectorFieldSpec::Direction::Forward);
}

TEST(VectorField, StreamlineDefaultsFollowTheBoxAndRange) {
  const auto c =
      load(pov("VectorField { field U; x L 1..30; y L 1..40; z L 1..1; range 0..0.5; streamlines { point { "
               "at L <5,5,0.5>; } } "
               "glyphs { } }"));
  const auto& v = c.vectorfields[0];
  ASSERT_TRUE(v.glyphs && v.streamlines);
  EXPECT_DOUBLE_EQ(v.streamlines->length, 2 * std::sqrt(30.0 * 30 + 40 * 40 + 1));
  EXPECT_DOUBLE_EQ(v.streamlines->stop, 0.5 / 1000);
  EXPECT_EQ(v.streamlines->direction, VectorFieldSpec::Direction::Both);
  EXPECT_DOUBLE_EQ(v.glyphs->scale, 2.0);
}

TEST(VectorField, PhysicalUnitsAreDividedByDx) {
  Domain d = cube(50, 0.5);
  const auto c =
      load(pov("VectorField { field U; streamlines { point { at <1,2,3>; } step 0.5; radius L 0.25; } }"), d);
  const auto& l = *c.vectorfields[0].streamlines;
  EXPECT_EQ(l.seeds[0], (Vec3{2, 4, 6}));
  EXPECT_EQ(l.step, 1.0);  // 0.5 physical = 1 cell
  EXPECT_EQ(l.radius, 0.25);
}

TEST(VectorField, ErrorsNameThePlaceAndTheCause) {
  auto msg = [](const std::string& body) {
    const ConfigError e = load_error(pov(body));
    return at(e) + " " + e.message();
  };
  EXPECT_EQ(msg("VectorField { x L 1..5; }"),
            "2:1 'VectorField' block without 'field' (required: the solver's vector field to show, e.g. "
            "FIELD_VELOCITY)");
  EXPECT_EQ(msg("VectorField { field U; stride 0; }"),
            "2:31 in 'stride': expected an integer of at least 1, found '0'");
  EXPECT_NE(msg("VectorField { field U; range 0.5..0.1; }").find("in 'range'"), std::string::npos);
  EXPECT_NE(msg("VectorField { field U; range -1..1; }").find("0 <= fmin < fmax"), std::string::npos);
  EXPECT_NE(msg("VectorField { field U; streamlines { step 1; } }").find("streamlines without seeds"),
            std::string::npos);
  EXPECT_NE(msg("VectorField { field U; streamlines { line { from <1,1,1>; to <2,2,2>; } } }")
                .find("'line' block without 'count'"),
            std::string::npos);
  EXPECT_NE(msg("VectorField { field U; streamlines { plane { from <1,1,1>; to <2,2,2>; count <2,2>; } } }")
                .find("axis-aligned rectangle"),
            std::string::npos);
  EXPECT_NE(msg("VectorField { field U; streamlines { line { from <1,1,1>; to <2,2,2>; count 20000; } } }")
                .find("a count from 1 to 10000"),
            std::string::npos);
  EXPECT_NE(
      msg("VectorField { field U; streamlines { point { at <1,1,1>; } step 0; } }").find("a positive step"),
      std::string::npos);
  EXPECT_NE(msg("VectorField { field U; streamlines { point { at <1,1,1>; } direction sideways; } }")
                .find("forward or backward or both"),
            std::string::npos);
  EXPECT_EQ(load_error(pov("VectorField { field U; }"), cube(128)).message(),
            "glyphs: 2097152 samples, a cone each, above 1048576: a larger stride or a smaller box");
  EXPECT_NE(msg("VectorField { field U; streamlines { plane { from <1,1,1>; to <1,50,50>; count <100,100>; } "
                "step 0.01; } }")
                .find("points a frame (seeds x length / step)"),
            std::string::npos);
  EXPECT_NE(msg("VectorField { field U; povvistype 4; }").find("povvistype 4 is not defined"),
            std::string::npos);
  EXPECT_NE(msg("VectorField { field U; glyph { } }").find("did you mean 'glyphs'"), std::string::npos);
}

TEST(VectorField, CheckDescribesIt) {
  const std::string text =
      pov("VectorField { field FIELD_VELOCITY; stride 2; range 0..0.017; streamlines { line { from L "
          "<3,3,27.5>; to L "
          "<47,3,27.5>; count 12; } } }");
  const ParameterFile f = ParameterFile::parse(text, "t.prm");
  const auto c = load_povray(f, cube(50));
  const std::string d = describe(f, c, cube(50));
  EXPECT_NE(d.find("VectorField 0 (line 2)"), std::string::npos) << d;
  EXPECT_NE(d.find("every 2 cells: 25 x 25 x 25 = 15625 samples of 3 values"), std::string::npos) << d;
  EXPECT_NE(d.find("12 seeds, RK4 steps of 0.5 cells"), std::string::npos) << d;
  EXPECT_NE(d.find("<3,3,27.5> <7,3,27.5>"), std::string::npos) << d;
}

}  // namespace
}  // namespace povstream::config::test
