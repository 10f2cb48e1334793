// Resource files looked up before a run: user files as the adaptor finds them (as written, then beside
// the parameter file), POV-Ray standard includes in POV-Ray's include path. Real files in a temporary
// directory.
#include "povstream/config/resources.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "test_support.hpp"

namespace povstream::config::test {
namespace {

namespace fs = std::filesystem;

class Resources : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("povstream-resources-" + std::to_string(::getpid()) + "-" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path write(const std::string& name, const std::string& text = "// resource\n") {
    const fs::path p = dir_ / name;
    fs::create_directories(p.parent_path());
    std::ofstream(p) << text;
    return p;
  }
  // The povray block `block` in DIR/run.prm, typed.
  PovrayConfig config(const std::string& block) {
    prm_ = write("run.prm", "povray {\n" + block + "\n}\n").string();
    return load_povray(ParameterFile::load(prm_), cube(10));
  }

  fs::path dir_;
  std::string prm_;
};

TEST_F(Resources, CandidatesAreTheAdaptorsRule) {
  EXPECT_EQ(user_resource_candidates("x.inc", "/runs/a/case.prm"),
            (std::vector<std::string>{"x.inc", "/runs/a/x.inc"}));
  EXPECT_EQ(user_resource_candidates("sub/x.inc", "case.prm"), (std::vector<std::string>{"sub/x.inc"}));
  EXPECT_EQ(user_resource_candidates("/abs/x.inc", "/runs/a/case.prm"),
            (std::vector<std::string>{"/abs/x.inc"}));
}

TEST_F(Resources, AUserFileBesideTheParameterFileIsFound) {
  const fs::path inc = write("inc/colors.inc");
  auto c = config("resource { file inc/colors.inc; }");
  check_resources(c, prm_, {});
  EXPECT_EQ(c.resources[0].lookup, "found: " + inc.string());
  EXPECT_TRUE(c.warnings.empty());
}

TEST_F(Resources, AnAbsoluteUserFileIsFoundAsWritten) {
  const fs::path inc = write("abs.inc");
  auto c = config("resource { file " + inc.string() + "; }");
  check_resources(c, prm_, {});
  EXPECT_EQ(c.resources[0].lookup, "found: " + inc.string());
}

TEST_F(Resources, AMissingUserFileIsAnErrorAtItsBlock) {
  auto c = config(" resource { file /nonexistent/thing.inc; }");
  const auto e = error_of([&] { check_resources(c, prm_, {}); });
  EXPECT_EQ(e.where().file, prm_);
  EXPECT_EQ(at(e), "2:2");
  EXPECT_EQ(e.message(),
            "resource file '/nonexistent/thing.inc' not found (tried '/nonexistent/thing.inc'): the adaptor "
            "cannot send it and refuses to open");
  auto r = config("resource { file Densities.dat; }");
  const auto rel = error_of([&] { check_resources(r, prm_, {}); });
  EXPECT_NE(rel.message().find("(tried 'Densities.dat', '" + (dir_ / "Densities.dat").string() + "')"),
            std::string::npos)
      << rel.message();
}

TEST_F(Resources, ADirectoryIsNotAResourceFile) {
  fs::create_directories(dir_ / "looks_like.inc");
  auto c = config("resource { file looks_like.inc; }");
  EXPECT_THROW(check_resources(c, prm_, {}), ConfigError);
}

TEST_F(Resources, AStandardIncludeIsLookedUpInPovRaysLibraryPath) {
  const fs::path inc = write("lib/include/textures.inc");
  PovrayLibraryPath lib{"/etc/povray/3.7/povray.ini",
                        {(dir_ / "lib").string(), (dir_ / "lib/include").string()}};
  auto c = config("resource { file \"textures.inc\"; }\n  resource { file \"textures.in\"; }");
  check_resources(c, prm_, lib);
  EXPECT_EQ(c.resources[0].lookup, "found in POV-Ray's include path: " + inc.string());
  EXPECT_EQ(c.resources[1].lookup,
            "not in POV-Ray's include path (Library_Path of /etc/povray/3.7/povray.ini)");
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_EQ(c.warnings[0].rfind(prm_ + ":3:3: warning: POV-Ray standard include \"textures.in\" is not in "
                                       "POV-Ray's include path (",
                                0),
            0u)
      << c.warnings[0];
}

TEST_F(Resources, WithoutAPovrayIniStandardIncludesAreLeftAlone) {
  auto c = config("resource { file \"textures.inc\"; }");
  check_resources(c, prm_, {});
  EXPECT_EQ(c.resources[0].lookup,
            "not looked up: no povray.ini found, so POV-Ray's include path is not known here");
  EXPECT_TRUE(c.warnings.empty());
}

TEST_F(Resources, PovrayIniLibraryPathEntries) {
  const char* home = std::getenv("HOME");
  const fs::path ini = write("povray.ini",
                             "; Library_Path=/commented/out\n"
                             "Library_Path=\"/usr/share/povray-3.7\"\n"
                             "  library_path = /opt/pov/include  \n"
                             "Width=640\n"
                             "+L/from/switch\n"
                             "Library_Path=%HOME%/pov\n");
  const auto lib = read_povray_ini(ini.string());
  EXPECT_EQ(lib.ini, ini.string());
  EXPECT_EQ(lib.dirs, (std::vector<std::string>{"/usr/share/povray-3.7", "/opt/pov/include", "/from/switch",
                                                std::string(home ? home : "%HOME%") + "/pov"}));
  EXPECT_TRUE(read_povray_ini((dir_ / "missing.ini").string()).ini.empty());
}

TEST_F(Resources, PoviniChoosesTheIni) {
  const fs::path ini = write("custom.ini", "Library_Path=/custom/include\n");
  const char* old = std::getenv("POVINI");
  const std::string saved = old ? old : "";
  ::setenv("POVINI", ini.c_str(), 1);
  const auto lib = find_povray_library_path();
  if (old)
    ::setenv("POVINI", saved.c_str(), 1);
  else
    ::unsetenv("POVINI");
  EXPECT_EQ(lib.ini, ini.string());
  EXPECT_EQ(lib.dirs, (std::vector<std::string>{"/custom/include"}));
}

}  // namespace
}  // namespace povstream::config::test
