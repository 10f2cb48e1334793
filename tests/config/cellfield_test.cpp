// CellField blocks (report section 6): boxes, flags, merge, and a placed error for every mistake.
#include <gtest/gtest.h>

#include "povstream/config/povray_config.hpp"
#include "test_support.hpp"

namespace povstream::config::test {
namespace {

// A povray block around `body` (line 2, column 3) with vis types 8 and 16 defined after it.
std::string pov(const std::string& body) {
  return "povray {\n  " + body +
         "\n  PovVisType { id 8; texture A; }\n  PovVisType { id 16; texture B; }\n}\n";
}

TEST(CellField, BoxesFlagsAndDefaults) {
  const auto c =
      load(pov("CellField { x L 40..60; flag { value 256; povvistype 8; } flag { value 512; wireframe; } }\n"
               "  CellField { field OTHER_FLAGS; z L 2..3; merge off; flag { value SOLID; } }"));
  ASSERT_EQ(c.cellfields.size(), 2u);
  const auto& a = c.cellfields[0];
  EXPECT_EQ(a.id, 0);
  EXPECT_EQ(a.box, (CellBox{{40, 1, 1}, {50, 50, 50}}));  // clamped to the 50-cell domain, warned
  EXPECT_EQ(a.whole_axis, (std::array<bool, 3>{false, true, true}));
  EXPECT_TRUE(a.merge);
  ASSERT_EQ(a.flags.size(), 2u);
  EXPECT_EQ(a.flags[0].value, 256u);
  EXPECT_EQ(a.flags[0].povvistype, 8);
  EXPECT_EQ(at(a.flags[0].where), "2:27");
  EXPECT_FALSE(a.flags[1].povvistype.has_value());
  EXPECT_TRUE(a.flags[1].wireframe);
  const auto& b = c.cellfields[1];
  EXPECT_EQ(b.id, 1);
  EXPECT_EQ(b.field, "OTHER_FLAGS");
  EXPECT_FALSE(b.merge);
  EXPECT_EQ(b.box, (CellBox{{1, 1, 2}, {50, 50, 3}}));
  EXPECT_EQ(b.flags[0].value, 256u);  // SOLID's built-in value; the solver may name it otherwise
  EXPECT_EQ(b.flags[0].name, "SOLID");
  EXPECT_EQ(b.flags[0].value_text(), "SOLID");
  EXPECT_EQ(a.flags[0].name, "");
  EXPECT_EQ(a.flags[0].value_text(), "256");
  EXPECT_EQ(c.fields(), (std::set<std::string>{"FLAG_FIELD", "OTHER_FLAGS"}));
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_NE(c.warnings[0].find("CellField x 40..60 reaches beyond the domain"), std::string::npos)
      << c.warnings[0];
}

TEST(CellField, FlagNamesAreCaseAndUnderscoreInsensitive) {
  const auto c =
      load(pov("CellField { flag { value moving_wall; } flag { value Inflow; } flag { value 3; } }"));
  ASSERT_EQ(c.cellfields[0].flags.size(), 3u);
  EXPECT_EQ(c.cellfields[0].flags[0].value, 512u);
  EXPECT_EQ(c.cellfields[0].flags[0].name, "moving_wall");
  EXPECT_EQ(c.cellfields[0].flags[1].value, 1024u);
  EXPECT_EQ(c.cellfields[0].flags[2].value, 3u);
  EXPECT_EQ(builtin_flag_value("MovingWall"), 512u);
  EXPECT_EQ(builtin_flag_value("no_slip"), 256u);
  EXPECT_EQ(builtin_flag_value("GRANITE"), 0u);
}

// A name may come from the solver (Adaptor::name_flag), so it is resolved at run time, not at parsing.
TEST(CellField, FlagNamesResolveAgainstTheSolversNames) {
  const auto c = load(pov(
      "CellField { flag { value NOSLIP; } flag { value SOLID; } flag { value 12; } flag { value NOSLPI; } "
      "flag { value GRANITE; } }"));
  const auto& f = c.cellfields[0].flags;
  ASSERT_EQ(f.size(), 5u);
  EXPECT_EQ(f[3].name, "NOSLPI");
  EXPECT_EQ(f[3].value, 0u) << "no built-in value";
  EXPECT_EQ(f[4].value, 0u);
  std::string why;
  // The solver named none of FLAG_FIELD's flags: the built-in table.
  EXPECT_EQ(resolve_flag(f[0], "FLAG_FIELD", {}, why), 256u);
  EXPECT_EQ(resolve_flag(f[1], "FLAG_FIELD", {}, why), 256u);
  EXPECT_EQ(resolve_flag(f[2], "FLAG_FIELD", {}, why), 12u);
  EXPECT_EQ(why, "");
  EXPECT_EQ(resolve_flag(f[3], "FLAG_FIELD", {}, why), 0u);
  EXPECT_NE(
      why.find("'NOSLPI' is no built-in flag name and the solver named no flag of FLAG_FIELD (built-in: "
               "FLUID 1, NOSLIP 256"),
      std::string::npos)
      << why;
  EXPECT_NE(why.find("; did you mean 'NOSLIP'?"), std::string::npos) << why;
  // waLBerla's registration order: NoSlip is bit 1. Names compare canonically; the built-in table is gone.
  const std::vector<SolverFlag> walberla{{"Fluid", 1}, {"NoSlip", 2}, {"UBB", 4}, {"Wide", 1ull << 40}};
  why.clear();
  EXPECT_EQ(resolve_flag(f[0], "FLAG_FIELD", walberla, why), 2u);
  EXPECT_EQ(resolve_flag(f[2], "FLAG_FIELD", walberla, why), 12u) << "an integer is used as it is";
  EXPECT_EQ(why, "");
  EXPECT_EQ(resolve_flag(f[1], "FLAG_FIELD", walberla, why), 0u) << "SOLID is no name the solver gave";
  EXPECT_EQ(why,
            "the solver named no flag 'SOLID' in FLAG_FIELD (it named Fluid 1, NoSlip 2, UBB 4, Wide "
            "1099511627776)");
  EXPECT_EQ(resolve_flag(f[3], "FLAG_FIELD", walberla, why), 0u);
  EXPECT_EQ(why,
            "the solver named no flag 'NOSLPI' in FLAG_FIELD (it named Fluid 1, NoSlip 2, UBB 4, Wide "
            "1099511627776); did you mean 'NoSlip'?");
  const std::vector<SolverFlag> granite{{"granite", 64}};
  EXPECT_EQ(resolve_flag(f[4], "FLAG_FIELD", granite, why), 64u);
}

TEST(CellField, MisspelledKeysAndBlocks) {
  EXPECT_STREQ(load_error(pov("CellField { flg { value 256; } }")).what(),
               "t.prm:2:15: unknown block 'flg' in CellField; did you mean 'flag'?");
  EXPECT_STREQ(load_error(pov("CellField { mrege off; flag { value 256; } }")).what(),
               "t.prm:2:15: unknown key 'mrege' in CellField; did you mean 'merge'?");
  EXPECT_STREQ(load_error(pov("CellField { flag { valeu 256; } }")).what(),
               "t.prm:2:22: unknown key 'valeu' in flag; did you mean 'value'?");
  EXPECT_STREQ(load_error(pov("CellField { flag { value 256; wirefame; } }")).what(),
               "t.prm:2:33: unknown key 'wirefame' in flag; did you mean 'wireframe'?");
  EXPECT_STREQ(load_error(pov("Celfield { flag { value 256; } }")).what(),
               "t.prm:2:3: unknown block 'Celfield' in povray; did you mean 'CellField'?");
  EXPECT_STREQ(load_error(pov("CellField { flag 256; }")).what(),
               "t.prm:2:15: 'flag' is a block in CellField: expected 'flag { ... }'");
}

TEST(CellField, BadFlagValues) {
  EXPECT_NE(load_error(pov("CellField { flag { value NOSLIP+1; } }")).message().find("a flag name such as"),
            std::string::npos);
  EXPECT_NE(load_error(pov("CellField { flag { value 0; } }")).message().find("a flag value from 1"),
            std::string::npos);
  EXPECT_NE(load_error(pov("CellField { flag { value -4; } }")).message().find("a flag value from 1"),
            std::string::npos);
  EXPECT_NE(load_error(pov("CellField { flag { value 2.5; } }")).message().find("in 'value'"),
            std::string::npos);
  const auto twice = load_error(pov("CellField { flag { value 256; } flag { value 2 * 128; } }"));
  EXPECT_STREQ(twice.what(),
               "t.prm:2:48: flag value 256 is given twice in this CellField (first at t.prm:2:15)");
  EXPECT_STREQ(load_error(pov("CellField { flag { value NOSLIP; } flag { value no_slip; } }")).what(),
               "t.prm:2:51: flag value no_slip is given twice in this CellField (first at t.prm:2:15)");
  // What two different names or a name and a number stand for is known at run time only.
  EXPECT_EQ(load(pov("CellField { flag { value 256; } flag { value NOSLIP; } flag { value SOLID; } }"))
                .cellfields[0]
                .flags.size(),
            3u);
  EXPECT_STREQ(
      load_error(pov("CellField { flag { povvistype 8; } }")).what(),
      "t.prm:2:15: 'flag' block without 'value' (required: the integer value of the flag to draw, e.g. 256)");
  EXPECT_NE(load_error(pov("CellField { x L 1..5; }")).message().find("CellField without a 'flag' block"),
            std::string::npos);
  EXPECT_NE(
      load_error(pov("CellField { merge maybe; flag { value 1; } }")).message().find("expected on or off"),
      std::string::npos);
  EXPECT_NE(
      load_error(pov("CellField { field 9x; flag { value 1; } }")).message().find("a flag field identifier"),
      std::string::npos);
}

TEST(CellField, BadBoxes) {
  EXPECT_STREQ(
      load_error(pov("CellField { x L 5..2; flag { value 1; } }")).what(),
      "t.prm:2:17: CellField range x 5..2 is reversed (the first bound is above the second); write x L "
      "2..5");
  EXPECT_STREQ(
      load_error(pov("CellField { z L 60..70; flag { value 1; } }")).what(),
      "t.prm:2:17: CellField box is empty after clamping to the domain: z 60..70 covers no cell of 1..50");
  EXPECT_NE(load_error(pov("CellField { y L 'nowhere'..3; flag { value 1; } }")).message().find("in 'y'"),
            std::string::npos);
}

TEST(CellField, UndefinedVisTypes) {
  EXPECT_STREQ(
      load_error(pov("CellField { flag { value 1; povvistype 8; } flag { value 2; povvistype 7; } }")).what(),
      "t.prm:2:74: povvistype 7 is not defined by any PovVisType block (defined ids: 8, 16)");
}

TEST(CellField, NeedsTheDomain) {
  const auto e = load_error(pov("CellField { flag { value 1; } }"), Domain{});
  EXPECT_NE(e.message().find("CellField needs the domain size"), std::string::npos) << e.what();
}

}  // namespace
}  // namespace povstream::config::test
