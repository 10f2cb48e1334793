// Key files and allow-lists (povstream keygen, serve --key/--allow, the adaptor's client_key): what is
// accepted, and errors that name the file and line.
#include "povstream/config/curve_keys.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdio>
#include <fstream>

#include "povstream/config/parameter_file.hpp"
#include "povstream/config/povray_config.hpp"

namespace {

using povstream::config::KeyFileError;
namespace cfg = povstream::config;

// Keys from zmq_curve_keypair (fixed here so the tests need no libzmq); the second has a '#' inside.
const std::string kPublic = "Yne@$w-vo<fVvi]a<NY6T1ed:M$fCG*[IaLV{hID";
const std::string kSecret = "D:)Q[IlAW!ahhC2ac:9*A}h:p?([4%wOTJ%JR%cs";
const std::string kHashKey = "Yne@$w-vo<fVvi]a<NY6T1ed:M$fCG*[IaLV{h#D";

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const KeyFileError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(CurveKeys, Z85KeysAreFortyCharactersOfTheAlphabetWithinThirtyTwoBits) {
  EXPECT_EQ(cfg::z85_key_problem(kPublic), "");
  EXPECT_EQ(cfg::z85_key_problem(kHashKey), "");
  EXPECT_NE(cfg::z85_key_problem(kPublic.substr(1)).find("is 39 characters long"), std::string::npos);
  EXPECT_NE(cfg::z85_key_problem(std::string(39, 'a') + ";").find("not Z85 at position 40"),
            std::string::npos);
  // A group's first digit is at most '@' (82 of 0..84): no key starts with '#', the comment mark.
  EXPECT_NE(cfg::z85_key_problem("#" + kPublic.substr(1)).find("characters 1..5 exceed 32 bits"),
            std::string::npos);
  // RFC 32's test vector: 0x86 0x4F 0xD2 0x6F 0xB5 0x59 0xF7 0x5B = "HelloWorld".
  const auto bytes = cfg::z85_decode_key("HelloWorld");
  EXPECT_EQ(bytes, (std::vector<std::uint8_t>{0x86, 0x4F, 0xD2, 0x6F, 0xB5, 0x59, 0xF7, 0x5B}));
}

TEST(CurveKeys, KeyFileWrittenByKeygenReadsBack) {
  const std::string text = cfg::key_file_text(kPublic, kSecret, "a.pub");
  const cfg::KeyFile k = cfg::parse_key_file(text, "a.key");
  EXPECT_EQ(k.public_key, kPublic);
  EXPECT_EQ(k.secret_key, kSecret);
  EXPECT_EQ(k.public_line, 5);
  // Without a public-key line the caller derives it.
  EXPECT_EQ(cfg::parse_key_file("  secret-key=" + kSecret + "\r\n", "b.key").public_key, "");
}

TEST(CurveKeys, KeyFileErrorsNameFileAndLineAndNeverEchoTheSecret) {
  EXPECT_EQ(error_of([] { cfg::parse_key_file("# c\n\nsecret: x\n", "s.key"); }),
            "s.key:3: expected 'public-key = KEY' or 'secret-key = KEY', found 'secret: x'");
  const std::string bad_secret =
      error_of([] { cfg::parse_key_file("secret-key = " + kSecret.substr(2) + "\n", "s.key"); });
  EXPECT_EQ(bad_secret, "s.key:1: secret-key is 38 characters long; a CURVE key in Z85 is 40");
  EXPECT_EQ(bad_secret.find(kSecret.substr(2)), std::string::npos);
  EXPECT_EQ(error_of([] { cfg::parse_key_file("public-key = abc\nsecret-key = " + kSecret, "s.key"); }),
            "s.key:1: public-key 'abc' is 3 characters long; a CURVE key in Z85 is 40");
  EXPECT_EQ(
      error_of([] { cfg::parse_key_file("secret-key = " + kSecret + "\nsecret-key = " + kSecret, "s.key"); }),
      "s.key:2: secret-key given twice (first at line 1)");
  EXPECT_NE(error_of([] {
              cfg::parse_key_file("public-key = " + kPublic + "\n", "p.key");
            }).find("p.key: no 'secret-key = KEY' line"),
            std::string::npos);
  // A .pub given where a key file belongs.
  EXPECT_NE(error_of([] {
              cfg::parse_key_file(cfg::public_file_text(kPublic, "a.key"), "a.pub");
            }).find("a.pub:1: a bare key, not 'secret-key = KEY': this looks like a public-key file"),
            std::string::npos);
}

TEST(CurveKeys, ReadingAKeyFileWarnsWhenOthersMayReadItAndNamesAMissingFile) {
  const std::string path = testing::TempDir() + "/curve_keys_test.key";
  std::ofstream(path) << cfg::key_file_text(kPublic, kSecret, "x.pub");
  ::chmod(path.c_str(), 0644);
  auto k = cfg::read_key_file(path);
  ASSERT_EQ(k.warnings.size(), 1u);
  EXPECT_NE(k.warnings[0].find("others may read it (mode 0644); chmod 600"), std::string::npos);
  ::chmod(path.c_str(), 0600);
  EXPECT_TRUE(cfg::read_key_file(path).warnings.empty());
  std::remove(path.c_str());
  EXPECT_EQ(error_of([&] { cfg::read_key_file(path); }),
            path + ": cannot read a key file: No such file or directory");
  EXPECT_EQ(error_of([] { cfg::read_allow_list(testing::TempDir()); }),
            testing::TempDir() + ": is a directory, not an allow-list");
}

TEST(CurveKeys, AllowListHasOneKeyPerLineWithComments) {
  const std::string text = "# clients\n\n" + kPublic + "\n" + kHashKey + "   # alice, a '#' inside\n" +
                           cfg::public_file_text(kPublic, "b.key") + "\t# indented comment\n";
  const auto keys = cfg::parse_allow_list(text, "c.allow");
  ASSERT_EQ(keys.size(), 3u);
  EXPECT_EQ(keys[0].key, kPublic);
  EXPECT_EQ(keys[0].line, 3);
  EXPECT_EQ(keys[1].key, kHashKey);
  EXPECT_EQ(keys[1].comment, "alice, a '#' inside");
  EXPECT_EQ(keys[2].comment, "povstream CURVE public key of b.key");
}

TEST(CurveKeys, AllowListErrorsNameFileAndLine) {
  EXPECT_EQ(error_of([] { cfg::parse_allow_list("# ok\n" + kPublic + "\nnot-a-key\n", "c.allow"); }),
            "c.allow:3: 'not-a-key' is not a public key: it is 9 characters long; a CURVE key in Z85 is 40");
  EXPECT_EQ(error_of([] { cfg::parse_allow_list(kPublic + " alice\n", "c.allow"); }),
            "c.allow:1: after the key, expected nothing or a '#' comment, found 'alice'");
  EXPECT_NE(error_of([] {
              cfg::parse_allow_list(cfg::key_file_text(kPublic, kSecret, "a.pub"), "a.key");
            }).find("a.key:5: 'public-key = KEY' is a key file's line"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              cfg::parse_allow_list("secret-key = " + kSecret, "a.key");
            }).find("a.key:1: a secret key"),
            std::string::npos);
  EXPECT_NE(
      error_of([] { cfg::parse_allow_list("# nobody\n", "e.allow"); }).find("e.allow: holds no public key"),
      std::string::npos);
}

cfg::PovrayConfig povray(const std::string& keys) {
  cfg::Domain d;
  d.cells = {8, 8, 8};
  return cfg::load_povray(cfg::ParameterFile::parse("povray {\n" + keys + "}\n", "k.prm"), d);
}

TEST(CurveKeys, PovrayBlockTakesAQuotedServerKeyAndAClientKeyFile) {
  // Braces and single slashes of Z85 inside quotes do not disturb the parameter-file syntax.
  const std::string key = "a{b}c/d<e>(f*" + kPublic.substr(13);
  ASSERT_EQ(cfg::z85_key_problem(key), "");
  const auto c = povray("  server_key \"" + key + "\";\n  client_key keys/rank.key;\n");
  EXPECT_EQ(c.server_key, key);
  EXPECT_EQ(c.client_key, "keys/rank.key");
  EXPECT_EQ(c.server_key_where.line, 2);
  // "//" would be cut by waLBerla even inside quotes: refused, pointing to the environment.
  try {
    povray("  server_key \"a{b}c//d<e>(f" + kPublic.substr(13) + "\";\n");
    FAIL() << "no error";
  } catch (const cfg::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("k.prm:2:20: '//' inside a quoted string"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("$POVSTREAM_SERVER_KEY"), std::string::npos) << e.what();
  }
  try {
    povray("  server_key \"abc\";\n");
    FAIL() << "no error";
  } catch (const cfg::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("k.prm:2:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("the server's CURVE public key"), std::string::npos) << e.what();
  }
}

}  // namespace
