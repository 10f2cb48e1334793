// Hostile input: nesting that would overflow the stack, NUL bytes, a byte order mark, bytes a terminal
// cannot show and tokens too long to echo. Each gives a ConfigError with a place, never a crash.
#include <gtest/gtest.h>

#include <string>

#include "povstream/config/povray_config.hpp"
#include "test_support.hpp"

namespace povstream::config::test {
namespace {

using namespace std::string_literals;  // "...\0..."s keeps the NUL bytes

std::string repeat(const std::string& s, int n) {
  std::string out;
  out.reserve(s.size() * n);
  for (int i = 0; i < n; ++i) out += s;
  return out;
}

TEST(Nesting, TwentyThousandNestedBlocksAreAnErrorAtTheBlockThatCrossesTheLimit) {
  const std::string text = "povray {\n" + repeat("a {", 20000) + repeat("}", 20000) + "\n}\n";
  const auto e = parse_error(text, "nest.prm");
  // povray is block 1, so the 256th `a` is the 257th block: it starts at column 1 + 255 * 3 of line 2.
  EXPECT_EQ(at(e), "2:766");
  EXPECT_EQ(e.message(),
            "block 'a' is nested too deeply: more than 256 blocks inside each other (the limit)");
}

TEST(Nesting, TheLimitItselfIsAccepted) {
  const std::string text = repeat("a {", kMaxNesting) + repeat("}", kMaxNesting);
  const auto f = ParameterFile::parse(text);
  const Block* b = &f.root();
  int depth = 0;
  while (!b->blocks.empty()) b = &b->blocks[0], ++depth;
  EXPECT_EQ(depth, kMaxNesting);
  EXPECT_THROW(ParameterFile::parse("a {" + text + "}"), ConfigError);
}

TEST(Nesting, FiftyThousandNestedParenthesesAreAnErrorAtTheParenthesisThatCrossesTheLimit) {
  const std::string text = "povray {\n spacing " + repeat("(", 50000) + "1" + repeat(")", 50000) + ";\n}\n";
  const auto e = load_error(text);
  EXPECT_EQ(at(e), "2:266");  // the 257th '(' (the value starts at column 10)
  EXPECT_EQ(e.message(),
            "in 'spacing': too deeply nested: more than 256 parentheses inside each other (the limit)");
}

TEST(Nesting, ParenthesesUpToTheLimitEvaluate) {
  Value v;
  v.text = repeat("(", kMaxNesting) + "7" + repeat(")", kMaxNesting);
  v.where = {"t.prm", 1, 1};
  EXPECT_EQ(eval_number(v, cube(1)), 7);
  v.text = "(" + v.text + ")";
  EXPECT_THROW(eval_number(v, cube(1)), ConfigError);
}

TEST(Nesting, LongRunsOfSignsDoNotRecurse) {
  Value v;
  v.text = repeat("-", 2000001) + "3";  // an odd number of minus signs
  v.where = {"t.prm", 1, 1};
  EXPECT_EQ(eval_number(v, cube(1)), -3);
  v.text = repeat("- +", 1000000) + "3";
  EXPECT_EQ(eval_number(v, cube(1)), 3);
}

TEST(NulByte, IsAnErrorAtItsPlaceNotTheEndOfTheFile) {
  const auto e = parse_error("povray {\n spacing 10;\0\n}\n"s, "nul.prm");
  EXPECT_STREQ(e.what(), "nul.prm:2:13: NUL byte (0x00) in the file: a parameter file is text");
  // Inside a comment, a string or a value, where the lexer would otherwise carry it along.
  EXPECT_EQ(at(parse_error("// a\0b\nk 1;"s)), "1:5");
  EXPECT_EQ(at(parse_error("k \"a\0\";"s)), "1:5");
  EXPECT_EQ(at(parse_error("k 1\0;"s)), "1:4");
}

TEST(ByteOrderMark, ALeadingOneIsSkippedAndColumnsCountFromAfterIt) {
  const auto f = ParameterFile::parse("\xEF\xBB\xBFpovray {\n spacing 10;\n}\n");
  const Block* p = f.root().find_block("povray");
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(at(p->where), "1:1");
  EXPECT_EQ(load_povray(f, cube(5)).spacing, 10);
  EXPECT_EQ(at(parse_error("\xEF\xBB\xBF spacing")), "1:2");
}

TEST(ByteOrderMark, ElsewhereItIsAnUnexpectedByteNamedPrintably) {
  const auto e = parse_error("povray {\n\xEF\xBB\xBF spacing 10;\n}\n");
  EXPECT_EQ(at(e), "2:1");
  EXPECT_EQ(e.message(), "expected a name or '}', found byte 0xEF");
}

TEST(UnexpectedBytes, AreNamedByValue) {
  EXPECT_EQ(parse_error("\x01").message(), "expected a name, found byte 0x01");
  EXPECT_EQ(parse_error("\xC3\xA4x 1;").message(), "expected a name, found byte 0xC3");
  const auto v = load_error("povray { spacing 1\x7F; }");
  EXPECT_EQ(v.message(), "in 'spacing': unexpected byte 0x7F");
  // A whole message stays printable even where user text is quoted verbatim.
  const auto q = load_error("povray { layout \"\x1B[31m\"; }");
  EXPECT_EQ(q.message().find('\x1B'), std::string::npos) << q.message();
  EXPECT_NE(q.message().find("\\x1B[31m"), std::string::npos) << q.message();
}

TEST(LongTokens, A200000DigitNumberIsAbbreviated) {
  const std::string digits(200000, '9');
  const auto e = load_error("povray {\n spacing " + digits + ";\n}\n");
  EXPECT_EQ(at(e), "2:10");
  EXPECT_EQ(e.message(),
            "in 'spacing': number out of range: " + std::string(32, '9') + "\xE2\x80\xA6(200000 characters)");
  EXPECT_LT(std::string(e.what()).size(), 200u);
}

TEST(LongTokens, EveryMessageQuotingUserTextIsShort) {
  const std::string name(100000, 'k');
  const std::string word(100000, 'w');
  const std::string cases[] = {
      "povray { " + name + " 1; }",                                 // unknown key
      "povray { " + name + " { } }",                                // unknown block
      "povray { spacing 'domain" + name + "'; }",                   // unknown variable
      "povray { spacing <1,2," + std::string(50000, '3') + ">; }",  // kind mismatch quotes the value
      "povray { spacing 1." + std::string(50000, '5') + "; }",      // not an integer
      "povray { layout " + word + "; }",                            // bad choice
      "povray { spacing 1 " + word + "; }",                         // trailing garbage
  };
  for (const std::string& text : cases) {
    const auto e = load_error(text);
    // The user's text is abbreviated to 32 characters; the rest is ours (the block's vocabulary).
    EXPECT_LT(std::string(e.what()).size(), 400u) << std::string(e.what()).substr(0, 500);
  }
}

TEST(LongTokens, ShortTokensAndLongPathsAreQuotedWhole) {
  const std::string path = "/" + std::string(150, 'p') + "/x.inc";
  const ConfigError e({"t.prm", 1, 1}, "resource file '" + path + "' not found");
  EXPECT_EQ(e.message(), "resource file '" + path + "' not found");
  EXPECT_EQ(load_error("povray { layout diagonal; }").message(),
            "in 'layout': expected seamless or patches, found 'diagonal'");
}

}  // namespace
// Found by fuzz_parameter_file (fuzz/corpus/fuzz_parameter_file/arithmetic-overflow-nan.prm): arithmetic
// on finite numbers overflowed to infinity, and infinity minus infinity is NaN, which eval_integer then
// converted to an integer (undefined behaviour; in practice a nonsense value) and positions carried
// into the scene. The overflow is an error at the operator that overflows.
TEST(Arithmetic, AnOverflowIsAnErrorAtTheOperatorNeverInfinityOrNaN) {
  const auto e = load_error("povray {\n spacing 1e308*10-1e308*10;\n}\n");
  EXPECT_EQ(at(e), "2:15");
  EXPECT_EQ(e.message(), "in 'spacing': number out of range: the arithmetic overflows");
  const Domain d = cube(50);
  for (const char* text :
       {"1e308*10", "-1e308-1e308", "1e300/1e-300", "'domainX'*1e307", "<1,2,1e308*1e308>"}) {
    Value v;
    v.text = text;
    v.where = {"t.prm", 1, 1};
    EXPECT_THROW(
        {
          if (v.text[0] == '<')
            (void)eval_vector(v, d);
          else
            (void)eval_number(v, d);
        },
        ConfigError)
        << text;
  }
  EXPECT_EQ(load("povray { spacing 1e308-1e308+3; }").spacing, 3);  // big but finite is fine
}

}  // namespace povstream::config::test
