// The DensField sections of Globals.inc, token by token after removing comments and whitespace.
//   Fixtures.*  against the tests' own expected sections (fixtures/expected-densfield<id>.inc) for the
//               configuration of fixtures/canal.prm. Always run.
//   Listings.*  conformance with the report's Listings 6 and 8 (POVSTREAM_SHARED_DIR/seed/listings), when
//               that directory exists (skipped, with the reason, when it does not). Only the two documented
//               deviations are excluded, explicitly:
//   1. `#declare densfield<id> = function{...}` instead of `density{function{...}}`: Listing 5's macro
//      evaluates its argument as dens(x,y,z), which POV-Ray 3.7 rejects for a density (verified).
//   2. the interpolation declare: the report spells the variable densfield<id>_interpolation (text,
//      Listing 6) and densfunction<id>_interpolation (Listing 8); unless the user declared the former, we
//      declare it from the latter if that is declared, else as 0.
//   3. the frame's include: the listing includes dat/<pid>/DensField<id>.inc and sums the processes'
//      functions in Globals.inc; the patches of a frame may change, so Globals.inc includes the frame's
//      dat/DensField<id>_<timestep>.inc (after checking that it exists), which defines
//      densfunction<id>(x,y,z) as that sum.
//   4. the box stands 1e-6 cell inside its cells (`<lo> + 1e-6, <hi> - 1e-6`), so that a pigment look on
//      its surface reads the cells there: POV-Ray's pattern is 0 at exactly 1 of its cube.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <sstream>

#include "configs.hpp"
#include "povstream/config/parameter_file.hpp"
#include "povstream/config/povray_config.hpp"
#include "povstream/scene/scene_writer.hpp"
#include "support.hpp"

namespace povstream::scene {
namespace {

using test::sdl_tokens;
using Tokens = std::vector<std::string>;

// Deviation 1 in the expected tokens: density{function{ F(x,y,z) }} -> function{ F(x,y,z) }.
void apply_function_declaration(Tokens& expected, const std::string& id, const std::string& sum_fn) {
  const Tokens call{sum_fn, "(", "x", ",", "y", ",", "z", ")"};
  Tokens from{"#declare", "densfield" + id, "=", "density", "{", "function", "{"};
  from.insert(from.end(), call.begin(), call.end());
  from.insert(from.end(), {"}", "}"});
  Tokens to{"#declare", "densfield" + id, "=", "function", "{"};
  to.insert(to.end(), call.begin(), call.end());
  to.push_back("}");
  ASSERT_TRUE(test::replace_once(expected, from, to)) << "deviation 1 not found in the listing";
}

// Deviation 3 in the expected tokens: the listing's include of process 0's file -> the check and include
// of the frame's file; the listing's sum of the processes (`listing_sum`) -> densfunction<id>.
void apply_frame_include(Tokens& expected, const std::string& id, const std::string& field,
                         const std::string& listing_sum) {
  const std::string df = "DensField" + id;
  const Tokens timestep{"str", "(", "timestep", ",", "0", ",", "0", ")"};
  Tokens file{"concat", "(", "\"dat/" + df + "_\"", ","};
  file.insert(file.end(), timestep.begin(), timestep.end());
  file.insert(file.end(), {",", "\".inc\"", ")"});
  Tokens to{"#if", "(", "!", "file_exists", "("};
  to.insert(to.end(), file.begin(), file.end());
  to.insert(to.end(), {")", ")", "#error", "concat", "(",
                       "\"povstream: DensField " + id + " (" + field + "): frame \"", ","});
  to.insert(to.end(), timestep.begin(), timestep.end());
  to.insert(to.end(), {",", "\" is not available, missing file dat/" + df + "_\"", ","});
  to.insert(to.end(), timestep.begin(), timestep.end());
  to.insert(to.end(), {",", "\".inc\\n\"", ")", "#end", "#include"});
  to.insert(to.end(), file.begin(), file.end());
  ASSERT_TRUE(test::replace_once(expected, {"#include", "concat", "(", "\"dat/0/" + df + ".inc\"", ")"}, to))
      << "the listing's include not found";
  int replaced = 0;
  for (auto& t : expected)
    if (t == listing_sum) t = "densfunction" + id, ++replaced;
  ASSERT_EQ(replaced, 2) << "the listing's sum is in densfield" << id << " and its FIELD_ function";
}

// Deviation 4 in the expected tokens: box{<lo>, <hi> -> box{<lo> + 1e-6, <hi> - 1e-6.
void apply_box_inset(Tokens& expected) {
  auto it = std::find(expected.begin(), expected.end(), "box");
  ASSERT_NE(it, expected.end()) << "the listing's box not found";
  it = std::find(it, expected.end(), ">");  // the end of <lo>
  ASSERT_NE(it, expected.end());
  it = expected.insert(it + 1, {"+", "1e-6"}) + 2;
  it = std::find(it, expected.end(), ">");  // the end of <hi>
  ASSERT_NE(it, expected.end());
  expected.insert(it + 1, {"-", "1e-6"});
}

// Deviation 2: our guarded declare (in the actual tokens) -> the listing's plain declare of
// `listing_name` (in the expected tokens it is replaced by the name we declare).
void apply_interpolation_declare(Tokens& expected, Tokens& actual, const std::string& id,
                                 const std::string& listing_name) {
  const std::string ours = "densfield" + id + "_interpolation";
  const std::string alias = "densfunction" + id + "_interpolation";
  // clang-format off
  const Tokens guarded{"#ifndef", "(", ours, ")",
                         "#ifdef", "(", alias, ")",
                           "#declare", ours, "=", alias, ";",
                         "#else",
                           "#declare", ours, "=", "0", ";",
                         "#end",
                       "#end"};
  // clang-format on
  const Tokens plain{"#declare", ours, "=", "0", ";"};
  ASSERT_TRUE(test::replace_once(actual, guarded, plain)) << "our interpolation declare changed";
  ASSERT_TRUE(test::replace_once(expected, {"#declare", listing_name, "=", "0", ";"}, plain))
      << "the listing's interpolation declare not found";
}

// The header lines of an expected section (" * densfield 0 from ...") must be in the actual one verbatim.
void expect_header_lines(const std::string& expected, const std::string& actual) {
  std::istringstream in(expected);
  int n = 0;
  for (std::string line; std::getline(in, line);)
    if (line.rfind(" * ", 0) == 0) {
      ++n;
      EXPECT_NE(actual.find(line + "\n"), std::string::npos) << "header line '" << line << "':\n" << actual;
    }
  EXPECT_EQ(n, 2) << "the expected section has a header of two lines";
}

// fixtures/canal.prm as tests/scene/configs.hpp builds it.
const config::PovrayConfig& canal() {
  static const auto cfg = test::listings4and7_config(config::Layout::Patches);
  return cfg;
}

TEST(Fixtures, SliceSectionIsTheExpected) {
  const auto& cfg = canal();
  const std::string section = densfield_section(cfg, cfg.densfields[0]);
  const std::string expected = test::fixture("expected-densfield0.inc");
  EXPECT_EQ(test::join(sdl_tokens(section)), test::join(sdl_tokens(expected))) << section;
  expect_header_lines(expected, section);
}

TEST(Fixtures, DensityBoxSectionIsTheExpected) {
  const auto& cfg = canal();
  const std::string section = densfield_section(cfg, cfg.densfields[1]);
  const std::string expected = test::fixture("expected-densfield1.inc");
  EXPECT_EQ(test::join(sdl_tokens(section)), test::join(sdl_tokens(expected))) << section;
  expect_header_lines(expected, section);
  // 1.02 - 0.98 is 0.04000000000000004 in double: printed with 15 significant digits.
  EXPECT_NE(section.find("0.98 + (densfunction1(x,y,z))*0.04\n"), std::string::npos) << section;
}

// Globals.inc has the banner of expected-densfield0.inc, then the sections in order.
TEST(Fixtures, GlobalsHasTheBannerThenTheSections) {
  const auto& cfg = canal();
  const std::string g = globals_inc(cfg);
  const std::string expected = test::fixture("expected-densfield0.inc");
  const auto first = expected.find("/////"), end = expected.find("\n\n", first);
  ASSERT_NE(first, std::string::npos);
  ASSERT_NE(end, std::string::npos);
  const std::string banner = expected.substr(first, end + 1 - first);
  ASSERT_EQ(std::count(banner.begin(), banner.end(), '\n'), 3) << banner;
  const auto b = g.find(banner), s0 = g.find(densfield_section(cfg, cfg.densfields[0])),
             s1 = g.find(densfield_section(cfg, cfg.densfields[1]));
  ASSERT_NE(b, std::string::npos) << g;
  ASSERT_NE(s0, std::string::npos) << g;
  ASSERT_NE(s1, std::string::npos) << g;
  EXPECT_LT(b, s0);
  EXPECT_LT(s0, s1);
}

// The same sections from the project's parameter file, through povstream::config.
TEST(Fixtures, ParsedCanalGivesTheSameSections) {
  config::Domain domain;
  domain.cells = {50, 50, 50};
  config::PovrayConfig parsed;
  try {
    parsed = config::load_povray(config::ParameterFile::load(test::fixture_path("canal.prm")), domain);
  } catch (const std::exception& e) {
    FAIL() << "config could not load fixtures/canal.prm: " << e.what();
  }
  parsed.layout = config::Layout::Patches;
  ASSERT_EQ(parsed.densfields.size(), 2u);
  ASSERT_EQ(parsed.resources.size(), 1u);
  EXPECT_EQ(parsed.resources[0].file, "blended-density.inc");
  EXPECT_FALSE(parsed.resources[0].standard);
  for (int i = 0; i < 2; ++i)
    EXPECT_EQ(densfield_section(parsed, parsed.densfields[std::size_t(i)]),
              densfield_section(canal(), canal().densfields[std::size_t(i)]));
}

#define POVSTREAM_NEEDS_SEED_LISTINGS() \
  if (const std::string why = test::seed_listings_missing(); !why.empty()) GTEST_SKIP() << why

TEST(Listings, Listing6IsTheSectionOfListing4) {
  POVSTREAM_NEEDS_SEED_LISTINGS();
  const auto cfg = test::listing4_config(config::Layout::Patches);
  const std::string section = densfield_section(cfg, cfg.densfields[0]);
  Tokens expected = sdl_tokens(test::seed_listing("listing06-expected-globals-densfield0.inc"));
  Tokens actual = sdl_tokens(section);
  apply_frame_include(expected, "0", "FIELD_VELOCITY", "densfunction0process0");
  apply_function_declaration(expected, "0", "densfunction0");
  apply_interpolation_declare(expected, actual, "0", "densfield0_interpolation");
  apply_box_inset(expected);
  EXPECT_EQ(test::join(actual), test::join(expected)) << section;
  // The header comment as in the listing.
  EXPECT_NE(section.find(" * densfield 0 from <1,1,25> to <50,50,25>\n"), std::string::npos) << section;
  EXPECT_NE(section.find(" * field id: FIELD_VELOCITY, range: 0..0.017\n"), std::string::npos) << section;
}

TEST(Listings, Listing8IsTheSectionOfListing7) {
  POVSTREAM_NEEDS_SEED_LISTINGS();
  const auto cfg = test::listings4and7_config(config::Layout::Patches);
  const std::string section = densfield_section(cfg, cfg.densfields[1]);
  Tokens expected = sdl_tokens(test::seed_listing("listing08-expected-globals-densfield1.inc"));
  Tokens actual = sdl_tokens(section);
  apply_frame_include(expected, "1", "FIELD_DENS", "densfunction1process0");
  apply_function_declaration(expected, "1", "densfunction1");
  apply_interpolation_declare(expected, actual, "1", "densfunction1_interpolation");
  apply_box_inset(expected);
  EXPECT_EQ(test::join(actual), test::join(expected)) << section;
  EXPECT_NE(section.find(" * densfield 1 from <10,10,1> to <40,25,50>\n"), std::string::npos) << section;
  EXPECT_NE(section.find(" * field id: FIELD_DENS, range: 0.98..1.02\n"), std::string::npos) << section;
  // 1.02 - 0.98 is 0.04000000000000004 in double: printed with 15 significant digits.
  EXPECT_NE(section.find("0.98 + (densfunction1(x,y,z))*0.04\n"), std::string::npos) << section;
}

TEST(Listings, Listing6BannerIsInGlobals) {
  POVSTREAM_NEEDS_SEED_LISTINGS();
  const auto cfg = test::listing4_config(config::Layout::Patches);
  const std::string g = globals_inc(cfg);
  const std::string listing = test::seed_listing("listing06-expected-globals-densfield0.inc");
  const std::string banner =
      "/////////////////////////////////////////////////////////////////////\n"
      "// density fields..\n"
      "/////////////////////////////////////////////////////////////////////\n";
  ASSERT_NE(listing.find(banner), std::string::npos);
  EXPECT_NE(g.find(banner), std::string::npos) << g;
  EXPECT_NE(g.find(densfield_section(cfg, cfg.densfields[0])), std::string::npos);
}

// The same sections from the report's parameter files, through povstream::config.
TEST(Listings, ParsedListing4And7GiveTheSameSections) {
  POVSTREAM_NEEDS_SEED_LISTINGS();
  const std::string dir = test::shared_dir() + "/seed/listings/";
  config::Domain domain;
  domain.cells = {50, 50, 50};
  const std::string text = test::read_bytes(dir + "listing04-densfield-velocity.prm") + "\n" +
                           test::read_bytes(dir + "listing07-densfield-density.prm");
  config::PovrayConfig parsed;
  try {
    // Two povray blocks in one file: the report adds Listing 7 to Listing 4's povray block.
    std::string merged = text;
    const auto second = merged.find("povray", merged.find("Listing 7"));
    ASSERT_NE(second, std::string::npos);
    // drop Listing 7's "povray {" and Listing 4's closing brace so both are one block
    const auto open = merged.find('{', second);
    merged.erase(second, open + 1 - second);
    const auto close = merged.rfind('}', merged.find("// Listing 7"));
    merged.erase(close, 1);
    parsed = config::load_povray(config::ParameterFile::parse(merged, "listing04+07.prm"), domain);
  } catch (const std::exception& e) {
    FAIL() << "config could not load Listings 4 and 7: " << e.what();
  }
  parsed.layout = config::Layout::Patches;
  const auto built = test::listings4and7_config(config::Layout::Patches);
  ASSERT_EQ(parsed.densfields.size(), 2u);
  for (int i = 0; i < 2; ++i)
    EXPECT_EQ(densfield_section(parsed, parsed.densfields[std::size_t(i)]),
              densfield_section(built, built.densfields[std::size_t(i)]));
}

}  // namespace
}  // namespace povstream::scene
