// The generic syntax: blocks, keys, flags, comments, strings, inline POV-Ray text and syntax errors.
#include "povstream/config/parameter_file.hpp"

#include <gtest/gtest.h>

#include "test_support.hpp"

namespace povstream::config::test {
namespace {

TEST(CanonicalName, LowercasesAndDropsUnderscores) {
  EXPECT_EQ(canonical_name("lookAt"), "lookat");
  EXPECT_EQ(canonical_name("look_at"), "lookat");
  EXPECT_EQ(canonical_name("no_shadow"), "noshadow");
  EXPECT_EQ(canonical_name("NOSHADOW"), "noshadow");
  EXPECT_EQ(canonical_name("Fade_Distance"), "fadedistance");
  EXPECT_EQ(canonical_name(""), "");
}

TEST(SourceLocation, FormatsFileLineColumn) {
  EXPECT_EQ((SourceLocation{"a.prm", 4, 12}).str(), "a.prm:4:12");
  const ConfigError e({"a.prm", 4, 12}, "expected ';'");
  EXPECT_STREQ(e.what(), "a.prm:4:12: expected ';'");
  EXPECT_EQ(e.message(), "expected ';'");
  EXPECT_EQ(e.where().line, 4);
}

TEST(Parse, KeysBlocksAndFlagsWithLocations) {
  const auto f = ParameterFile::parse(
      "povray {\n"
      "  spacing 10;\n"
      "  hollow;\n"
      "  camera { lookAt L <1,2,3>; }\n"
      "}\n",
      "x.prm");
  EXPECT_EQ(f.path(), "x.prm");
  ASSERT_EQ(f.root().blocks.size(), 1u);
  const Block& p = f.root().blocks[0];
  EXPECT_EQ(p.name, "povray");
  EXPECT_EQ(at(p.where), "1:1");
  ASSERT_EQ(p.keys.size(), 2u);
  EXPECT_EQ(p.keys[0].name, "spacing");
  EXPECT_EQ(p.keys[0].value.text, "10");
  EXPECT_EQ(at(p.keys[0].where), "2:3");
  EXPECT_EQ(at(p.keys[0].value.where), "2:11");
  EXPECT_EQ(p.keys[1].name, "hollow");
  EXPECT_TRUE(p.keys[1].value.empty());
  EXPECT_EQ(at(p.keys[1].value.where), "3:3");  // an empty value sits at its key
  const Block* cam = p.find_block("camera");
  ASSERT_NE(cam, nullptr);
  EXPECT_EQ(at(cam->where), "4:3");
  EXPECT_EQ(cam->find_key("lookat")->value.text, "L <1,2,3>");
  EXPECT_EQ(at(cam->find_key("lookat")->value.where), "4:19");
}

TEST(Parse, NamesAreCaseInsensitiveAndUnderscoresOptional) {
  const auto f = ParameterFile::parse("PovRay { Look_At 1; no_shadow; Sample_X 2; lowerLeft 3; }");
  const Block* p = f.root().find_block("povray");
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->find_key("lookAt")->value.text, "1");
  EXPECT_EQ(p->find_key("LOOKAT")->value.text, "1");
  EXPECT_NE(p->find_key("noshadow"), nullptr);
  EXPECT_NE(p->find_key("NoShadow"), nullptr);
  EXPECT_EQ(p->find_key("samplex")->value.text, "2");
  EXPECT_EQ(p->find_key("lower_left")->value.text, "3");
  EXPECT_EQ(p->find_key("lowerleft")->name, "lowerLeft");  // the name as written is kept
  EXPECT_EQ(p->find_key("nope"), nullptr);
}

TEST(Parse, RepeatedAndNestedBlocksKeepOrder) {
  const auto f = ParameterFile::parse(
      "a { b { c { k 1; } } }\n"
      "resource { file one; }\n"
      "Resource { file two; }\n"
      "RESOURCE { file three; }\n"
      "a { again; }\n");
  const auto res = f.root().find_blocks("resource");
  ASSERT_EQ(res.size(), 3u);
  EXPECT_EQ(res[0]->find_key("file")->value.text, "one");
  EXPECT_EQ(res[1]->find_key("file")->value.text, "two");
  EXPECT_EQ(res[2]->find_key("file")->value.text, "three");
  EXPECT_EQ(f.root().find_blocks("a").size(), 2u);
  EXPECT_EQ(f.root().find_block("a")->blocks[0].blocks[0].find_key("k")->value.text, "1");
  EXPECT_EQ(f.root().blocks.size(), 5u);
}

TEST(Parse, LastKeyOfANameWins) {
  const auto f = ParameterFile::parse("b { spacing 1; Spacing 2; }");
  EXPECT_EQ(f.root().find_block("b")->find_key("spacing")->value.text, "2");
  EXPECT_EQ(f.root().find_block("b")->keys.size(), 2u);
}

TEST(Parse, BraceOnTheNextLineOpensABlock) {
  const auto f = ParameterFile::parse("PovVisType\n{\n  id 3;\n}\n");
  ASSERT_NE(f.root().find_block("povvistype"), nullptr);
  EXPECT_EQ(f.root().find_block("povvistype")->find_key("id")->value.text, "3");
}

TEST(Parse, EmptyFileAndCommentOnlyFileHaveNoBlocks) {
  EXPECT_TRUE(ParameterFile::parse("").root().blocks.empty());
  EXPECT_TRUE(ParameterFile::parse("// nothing\n/* at\n all */  \n").root().blocks.empty());
}

TEST(Parse, CommentsInOddPlaces) {
  // One /* */ per line, and `//` only after it: waLBerla's line filter reads this as povstream does.
  const auto f = ParameterFile::parse(
      "/* before */ povray { // after brace\n"
      "  spacing /* before value */ 10 ; // after ;\n"
      "  filename a/b/c; /* a\n multi-line comment */ hollow;\n"
      "  /**/ track;\n"
      "  texture/**/;\n"
      "} // end\n");
  const Block* p = f.root().find_block("povray");
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->find_key("spacing")->value.text, "10");
  EXPECT_EQ(at(p->find_key("spacing")->value.where), "2:30");
  EXPECT_EQ(p->find_key("filename")->value.text, "a/b/c");  // single slashes are not comments
  EXPECT_NE(p->find_key("hollow"), nullptr);
  EXPECT_TRUE(p->find_key("track")->value.empty());
  EXPECT_TRUE(p->find_key("texture")->value.empty());
}

TEST(Parse, CommentsAsWalberlaReadsThem) {
  // A comment over lines holding a quote and '//', code after its '*/' and a new comment opening there,
  // '//' after the code of a line cutting a "/*" off, "*/" in a string with no "/*" before it.
  const auto f = ParameterFile::parse(
      "b {\n"
      "  /* a comment \"with a quote\n"
      "     over // lines */ a 1; /* one more\n"
      "  */ c 2; // cut here /* not a comment start */ /* nor this\n"
      "  d \"x */ y\";\n"
      "}\n");
  const Block* b = f.root().find_block("b");
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(b->find_key("a")->value.text, "1");
  EXPECT_EQ(b->find_key("c")->value.text, "2");
  EXPECT_EQ(b->find_key("d")->value.text, "\"x */ y\"");
  EXPECT_EQ(b->keys.size(), 3u);
}

// The four messages, each whole once.
const std::string kSchemeCut =
    "waLBerla cuts every line at its first '//', so it would read 'tcp:' here and lose the rest of the line; "
    "write the endpoint without '//': tcp:localhost:5555 (povstream adds the '//')";
const std::string kCutInString =
    "'//' inside a quoted string: waLBerla cuts every line at its first '//', even inside quotes, and would "
    "lose the rest of this line; remove the '//' from the string";
const std::string kOpenInString =
    "'/*' inside a quoted string: waLBerla starts a comment at '/*' even inside quotes and would not read "
    "the rest of the string; remove the '/*' from the string";
const std::string kCutInComment =
    "'//' inside a /* */ comment: waLBerla cuts every line at its first '//' before it looks for '*/', so "
    "for it this comment would not end on this line but swallow the lines up to the next '*/'; remove the "
    "'//' from the comment, or end the comment before it";
const std::string kSecondComment =
    "second '/*' on this line: waLBerla removes only the first /* */ of a line and would read this one as "
    "text; put this comment on a line of its own, or use a '//' comment at the end of the line";

TEST(ParseError, WhereWalberlasCommentFilterWouldReadOtherwise) {
  struct Case {
    const char* text;
    const char* at;
    std::string message;  // whole, or how it starts
  };
  const Case cases[] = {
      // 1. `//` after an endpoint's transport (or any scheme).
      {"povray {\n  server tcp://localhost:5555; // comment\n}", "2:14", kSchemeCut},
      {"k ipc:///tmp/s;", "1:7", "waLBerla cuts every line at its first '//', so it would read 'ipc:'"},
      {"k inproc://x;", "1:10", "waLBerla cuts every line at its first '//', so it would read 'inproc:'"},
      {"k http://example.org;", "1:8",
       "waLBerla cuts every line at its first '//', so it would read 'http:' here and lose the rest of the "
       "line; write the value without '//'"},
      // 2. `//` and `/*` inside a quoted string.
      {"r {\n  file \"a//b.inc\";\n}", "2:10", kCutInString},
      {"r { file \"a/*b*/.inc\"; }", "1:12", kOpenInString},
      // 3. `//` inside a /* */ closing later on the line: also a "*/" sharing its '/' with the "//", and
      // after a multi-line comment has ended on the line.
      {"povray {\n  spacing 10; /* see http://x */ hollow;\n}", "2:27", kCutInComment},
      {"a 1; /* x *// b 2;\n", "1:12", kCutInComment},
      {"/* a\n b */ c 1; /* d // e */\n", "2:17", kCutInComment},
      // 4. A second /* after a /* */ closed on the line: closed or not, also after a multi-line comment.
      {"povray {\n  spacing /* a */ 10 /* b */;\n}", "2:22", kSecondComment},
      {"  /**/ track/**/;\n", "1:13", kSecondComment},
      {"a /* x */ 1; /* y\n*/\n", "1:14", kSecondComment},
      {"/* a\n b */ c /* d */ 1; /* e */\n", "2:20", kSecondComment},
  };
  for (const Case& c : cases) {
    const auto e = parse_error(c.text);
    EXPECT_EQ(at(e), c.at) << c.text;
    EXPECT_EQ(e.message().substr(0, c.message.size()), c.message) << c.text;
  }
  // A CURVE key is told where else it can go.
  const auto key = parse_error("povray { server_key \"rq:rM>}U?@Lns47E1%kR.o//n%FcmmsL/@{H8]yf7\"; }");
  EXPECT_EQ(at(key), "1:44");
  EXPECT_NE(key.message().find("$POVSTREAM_SERVER_KEY"), std::string::npos) << key.message();
}

TEST(Parse, CommentLikeTextThatWalberlaReadsAlike) {
  // The endpoint without "//" is plain text to both.
  const auto f = ParameterFile::parse("povray { server tcp:localhost:5555; // comment\n}");
  EXPECT_EQ(f.root().find_block("povray")->find_key("server")->value.text, "tcp:localhost:5555");
  // In strings: single slashes, '*/' alone, ';' and '{'.
  const auto s = ParameterFile::parse("r { file \"a/b*/c.inc\"; other \"x;y{\"; }");
  EXPECT_EQ(s.root().find_block("r")->find_key("file")->value.text, "\"a/b*/c.inc\"");
  EXPECT_EQ(s.root().find_block("r")->find_key("other")->value.text, "\"x;y{\"");
  // A comment open over several lines may hold '//': waLBerla reads on to its '*/' as well.
  const auto m = ParameterFile::parse("/* see http://x\n   and // this\n*/ a 1;\n");
  EXPECT_EQ(m.root().find_key("a")->value.text, "1");
  // After the end of a multi-line comment the first "/*" of the line is one waLBerla removes.
  const auto after = ParameterFile::parse("/* a\n b */ c /* d */ 1;\n");
  EXPECT_EQ(after.root().find_key("c")->value.text, "1");
}

TEST(Parse, WalberlasOwnSampleFiles) {
  // Lines of waLBerla's apps/tutorials/lbm/01_BasicLBM.prm and apps/showcases/FreeSurface/MovingDrop.prm:
  // tabs, comments at line ends, a multi-line comment holding '*' and '/'.
  const auto f = ParameterFile::parse(
      "\n"
      "Parameters \n"
      "{\n"
      "\tomega           1.8;\n"
      "\tinitialVelocity < 0.1, 0, 0 >;\n"
      "\ttimesteps       10000;\n"
      "\n"
      "\tremainingTimeLoggerFrequency 3; // in seconds\n"
      "}\n"
      "\n"
      "Boundaries \n"
      "{\n"
      "\tvelocity0 < 0.1, 0, 0 >; // velocity of cells where Velocity0 boundary is set\n"
      "\tpressure0 1.1;\t\t     // pressure of cells where Pressure0 boundary is set\n"
      "    \n"
      "    /* \n"
      "       possible sub-blocks: documentation for the subblocks can be found in "
      "src/geometry/initializers/BoundaryFrom*.h\n"
      "       \t   - CellInterval\t BoundaryFromCellInterval.h\n"
      "       \t   - Border          BoundaryFromDomainBorder.h\n"
      "    */\n"
      "    \n"
      "\tBorder { direction W;    walldistance -1;  Velocity0 {} }\n"
      "\tBorder { direction S,N;  walldistance -1;  NoSlip    {} }\n"
      "\t\t\n"
      "\t// load obstacle geometry from file\n"
      "\tGrayScaleImage\n"
      "\t{ \n"
      "\t\tfile                 waLBerla.png;\n"
      "\t\tBoundaryValueMapping {\n"
      "\t\t\tNoSlip   {}\n"
      "\t\t\tvalue    0;\n"
      "\t\t}\n"
      "\t}\n"
      "}\n"
      "\n"
      "DomainParameters\n"
      "{\n"
      "   dropDiameter      20;\n"
      "   dropCenterFactor  < 1, 1, 1 >;    // values multiplied with dropDiameter\n"
      "   poolHeightFactor  0;              // value multiplied with dropDiameter\n"
      "}\n");
  const Block* params = f.root().find_block("Parameters");
  ASSERT_NE(params, nullptr);
  EXPECT_EQ(params->find_key("initialVelocity")->value.text, "< 0.1, 0, 0 >");
  EXPECT_EQ(params->find_key("remainingTimeLoggerFrequency")->value.text, "3");
  const Block* b = f.root().find_block("Boundaries");
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(b->find_key("pressure0")->value.text, "1.1");
  EXPECT_EQ(b->find_blocks("Border").size(), 2u);
  EXPECT_EQ(b->find_block("GrayScaleImage")->find_key("file")->value.text, "waLBerla.png");
  EXPECT_EQ(f.root().find_block("DomainParameters")->find_key("poolHeightFactor")->value.text, "0");
}

TEST(Parse, InlinePovrayTextIsKeptVerbatimWithCommentsRemoved) {
  // The report's own spelling (section 3.2): a comment inside the braces, the ';' on the next line.
  const auto f = ParameterFile::parse(
      "PovVisType {\n"
      "  texture pigment{\n"
      "    rgbt 0.9 // almost transparent surface texture\n"
      "  };\n"
      "  interior interior { ior 1.33 media { absorption <0.05,0.05,0> } };\n"
      "  macro M /* the macro */;\n"
      "}\n");
  const Block* v = f.root().find_block("povvistype");
  EXPECT_EQ(v->find_key("texture")->value.text, "pigment{\n    rgbt 0.9 \n  }");
  EXPECT_EQ(v->find_key("interior")->value.text, "interior { ior 1.33 media { absorption <0.05,0.05,0> } }");
  EXPECT_EQ(v->find_key("macro")->value.text, "M");
}

TEST(Parse, VectorMaySpanLines) {
  const auto f = ParameterFile::parse("c { position L <1,\n   2,\n   3>; }");
  EXPECT_EQ(f.root().find_block("c")->find_key("position")->value.text, "L <1,\n   2,\n   3>");
}

TEST(Parse, WindowsLineEndingsAndTabs) {
  const auto f = ParameterFile::parse("povray {\r\n\tspacing\t10;\r\n\tcamera\r\n\t{\r\n\t}\r\n}\r\n");
  const Block* p = f.root().find_block("povray");
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->find_key("spacing")->value.text, "10");
  EXPECT_EQ(at(p->find_key("spacing")->value.where), "2:10");
  EXPECT_NE(p->find_block("camera"), nullptr);
}

TEST(ValueAt, PointsIntoTheSourceAcrossCutComments) {
  const auto f = ParameterFile::parse("k a /* xx */ b;\nn d /* y\nz */ c;\nm <1,\n  2>;");
  const Value& v = f.root().find_key("k")->value;
  EXPECT_EQ(v.text, "a   b");
  EXPECT_EQ(at(v.at(0)), "1:3");
  EXPECT_EQ(at(v.at(4)), "1:14");  // 'b', after a cut comment
  const Value& n = f.root().find_key("n")->value;
  EXPECT_EQ(n.text, "d   c");
  EXPECT_EQ(at(n.at(4)), "3:6");  // 'c', after a comment that spans a line break
  const Value& m = f.root().find_key("m")->value;
  EXPECT_EQ(at(m.at(m.text.find('2'))), "5:3");
}

TEST(ValueAt, CountsCharactersNotBytes) {
  const auto f = ParameterFile::parse("/* \xc3\xa4\xc3\xb6 */ k 1;");
  EXPECT_EQ(at(f.root().find_key("k")->where), "1:10");
}

TEST(Load, ReadsAFileAndReportsUnreadableOnes) {
  const auto e = error_of([] { ParameterFile::load("/nonexistent/povstream.prm"); });
  EXPECT_EQ(e.where().file, "/nonexistent/povstream.prm");
  EXPECT_EQ(at(e), "0:0");
  EXPECT_STREQ(e.what(), "/nonexistent/povstream.prm: cannot read file: No such file or directory");
  EXPECT_NE(e.message().find("cannot read"), std::string::npos);
  const auto d = error_of([] { ParameterFile::load("/tmp"); });
  EXPECT_NE(d.message().find("directory"), std::string::npos);
}

// --- syntax errors: file, line, column and what was expected ------------------------------------------

TEST(ParseError, MissingSemicolonBeforeNextLine) {
  const auto e = parse_error("povray {\n  filename /x;\n\n   spacing 10\n  camera { }\n}\n", "listing.prm");
  EXPECT_STREQ(e.what(), "listing.prm:4:12: expected ';' after value of 'spacing'");
}

TEST(ParseError, MissingSemicolonBeforeClosingBrace) {
  const auto e = parse_error("resource { file Densities.dat }");
  EXPECT_EQ(at(e), "1:17");
  EXPECT_EQ(e.message(), "expected ';' after value of 'file'");
}

TEST(ParseError, MissingSemicolonAtEndOfFile) {
  const auto e = parse_error("spacing 10");
  EXPECT_EQ(at(e), "1:9");
  EXPECT_EQ(e.message(), "expected ';' after value of 'spacing'");
  const auto c = parse_error("spacing 10 // no semicolon");
  EXPECT_EQ(at(c), "1:9");
}

TEST(ParseError, FlagWithoutSemicolon) {
  const auto e = parse_error("PovVisType {\n  hollow\n  track;\n}");
  EXPECT_EQ(at(e), "2:3");
  EXPECT_EQ(e.message(), "expected ';' after 'hollow' (or '{' to open a block)");
  const auto b = parse_error("photons { collect }");
  EXPECT_EQ(at(b), "1:11");
  EXPECT_EQ(b.message(), "expected ';' after 'collect' (or '{' to open a block)");
}

TEST(ParseError, UnterminatedBlock) {
  const auto e = parse_error("povray {\n  camera {\n    lookAt L <1,2,3>;\n}\n");
  EXPECT_EQ(at(e), "1:1");
  EXPECT_EQ(e.message(), "unterminated block 'povray': expected '}' before end of file");
}

TEST(ParseError, StrayClosingBrace) {
  const auto e = parse_error("povray { spacing 1; }\n}\n");
  EXPECT_EQ(at(e), "2:1");
  EXPECT_EQ(e.message(), "stray '}': no block is open here");
}

TEST(ParseError, UnterminatedComment) {
  const auto e = parse_error("povray {\n  /* never closed\n  spacing 1;\n}\n");
  EXPECT_EQ(at(e), "2:3");
  EXPECT_EQ(e.message(), "unterminated comment: '/*' is never closed by '*/'");
  const auto v = parse_error("k 1 /* open;\n");
  EXPECT_EQ(at(v), "1:5");
}

TEST(ParseError, UnterminatedString) {
  const auto e = parse_error("resource {\n  file \"textures.inc;\n}\n");
  EXPECT_EQ(at(e), "2:8");
  EXPECT_EQ(e.message(), "unterminated string: '\"' is never closed on its line");
}

TEST(ParseError, UnbalancedBracesInInlineText) {
  const auto e = parse_error("PovVisType {\n  texture pigment{ rgbt 0.9 ;\n}\n");
  EXPECT_EQ(at(e), "2:18");
  EXPECT_NE(e.message().find("unbalanced braces in value of 'texture'"), std::string::npos);
  const auto eof = parse_error("k pigment{ rgbt 0.9 ");
  EXPECT_EQ(at(eof), "1:10");
  EXPECT_EQ(eof.message(), "unbalanced braces in value of 'k': '{' is never closed");
}

TEST(ParseError, SemicolonAfterABlockExplainsWhy) {
  const auto e = parse_error("povray {\n  camera { lookAt L <1,1,1>; };\n}");
  EXPECT_EQ(at(e), "2:31");
  EXPECT_EQ(e.message(),
            "unexpected ';' after block 'camera': a block ends with '}' alone (a name followed by '{' always "
            "opens a block)");
}

TEST(ParseError, SomethingThatIsNotAName) {
  const auto e = parse_error("povray {\n  5 spacing;\n}");
  EXPECT_EQ(at(e), "2:3");
  EXPECT_EQ(e.message(), "expected a name or '}', found '5'");
  const auto top = parse_error(";");
  EXPECT_EQ(top.message(), "expected a name, found ';'");
}

}  // namespace
}  // namespace povstream::config::test
