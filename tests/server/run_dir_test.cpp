// Where a run writes under --out: hostile `filename`s, and the rule for runs that share the root.
#include "run_dir.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>

#include "povstream/server/manifest.hpp"
#include "povstream/test/temp_dir.hpp"

namespace fs = std::filesystem;
using povstream::server::choose_run_dir;
using povstream::server::Manifest;
using povstream::server::ManifestEntry;
using povstream::server::run_dir_name;
using povstream::server::safe_run_name;

using povstream::test::TempDir;

namespace {

std::string safe(const std::string& name, std::string* why) {
  return safe_run_name(name, why);
}

auto nobody = [](const std::string&) { return false; };

void manifest_of(const fs::path& dir, std::optional<std::uint64_t> run, int frames) {
  fs::create_directories(dir);
  Manifest m(dir.string(), run);
  for (int f = 0; f < frames; ++f) m.add(ManifestEntry{std::uint64_t(f), f * 10, 0, 0});
  if (frames == 0) m.write();
}

}  // namespace

TEST(RunDir, PlainNamesStayAsTheyAre) {
  std::string why;
  EXPECT_EQ(safe("canal", &why), "canal");
  EXPECT_EQ(why, "");
  EXPECT_EQ(safe("cases/canal-2.run+1", &why), "cases/canal-2.run+1");
  EXPECT_EQ(why, "");
}

TEST(RunDir, AbsolutePathsAreTakenRelativeToTheRoot) {
  std::string why;
  EXPECT_EQ(safe("/abs/path", &why), "abs/path");
  EXPECT_EQ(why, "");
  EXPECT_EQ(safe("///abs", &why), "abs");
}

TEST(RunDir, DotDotAndEmptyComponentsAreRefusedWithAReason) {
  std::string why;
  EXPECT_EQ(safe("../x", &why), "");
  EXPECT_NE(why.find("'..' component"), std::string::npos) << why;
  EXPECT_EQ(safe("a/../../b", &why), "");
  EXPECT_NE(why.find("'..' component"), std::string::npos) << why;
  EXPECT_EQ(safe("a/./b", &why), "");
  EXPECT_NE(why.find("'.' component"), std::string::npos) << why;
  EXPECT_EQ(safe("a//b", &why), "");
  EXPECT_NE(why.find("empty path component"), std::string::npos) << why;
  EXPECT_EQ(safe("/", &why), "");
  EXPECT_NE(why.find("names no directory"), std::string::npos) << why;
  EXPECT_EQ(safe("..", &why), "");
  EXPECT_FALSE(why.empty());
}

TEST(RunDir, AnEmptyNameIsNotSetAndNoProblem) {
  std::string why = "stale";
  EXPECT_EQ(safe("", &why), "");
  EXPECT_EQ(why, "");
}

TEST(RunDir, OddCharactersBecomeUnderscores) {
  std::string why;
  // "é" is two bytes in UTF-8: two underscores.
  EXPECT_EQ(safe("név with spaces", &why), "n__v_with_spaces");
  EXPECT_EQ(why, "");
  EXPECT_EQ(safe("a\\b;c\"d$(e)`\n", &why), "a_b_c_d__e___");
  EXPECT_EQ(safe(std::string("nul\0x", 5), &why), "nul_x");
}

TEST(RunDir, VeryLongNamesAreRefused) {
  std::string why;
  EXPECT_EQ(safe(std::string(povstream::server::kMaxRunNameComponent, 'a'), &why),
            std::string(povstream::server::kMaxRunNameComponent, 'a'));
  EXPECT_EQ(safe(std::string(povstream::server::kMaxRunNameComponent + 1, 'a'), &why), "");
  EXPECT_NE(why.find("longer than"), std::string::npos) << why;
  std::string deep;
  for (int i = 0; i < 200; ++i) deep += "ab/";
  deep += "c";
  EXPECT_EQ(safe(deep, &why), "");
  EXPECT_NE(why.find("longer than"), std::string::npos) << why;
  EXPECT_EQ(safe(std::string(100000, 'x'), &why), "");
}

TEST(RunDir, TheFoldersOfARunDirectoryAreNotRunNames) {
  std::string why;
  for (const char* n : {"dat", "png", "res", "log", "dat/x"}) {
    EXPECT_EQ(safe(n, &why), "") << n;
    EXPECT_NE(why.find("folder of a run directory"), std::string::npos) << why;
  }
  EXPECT_EQ(safe("x/dat", &why), "x/dat");
}

TEST(RunDir, RunIdsAreSixteenHexDigits) {
  EXPECT_EQ(run_dir_name(0xabc), "run-0000000000000abc");
  EXPECT_EQ(run_dir_name(0xffffffffffffffffull), "run-ffffffffffffffff");
}

TEST(RunDir, TheFirstRunAndItsRestartsWriteToTheRoot) {
  TempDir t;
  const std::string root = (t.path() / "out").string();
  auto d = choose_run_dir(root, 7, "", nobody);
  EXPECT_EQ(d.path, root);
  EXPECT_FALSE(d.resume);
  EXPECT_EQ(d.note, "");
  manifest_of(root, 7, 3);
  d = choose_run_dir(root, 7, "", nobody);
  EXPECT_EQ(d.path, root);
  EXPECT_TRUE(d.resume);
}

TEST(RunDir, AnotherRunGoesToARunDirectoryUnderTheRoot) {
  TempDir t;
  const std::string root = t.path().string();
  manifest_of(root, 7, 2);
  const auto d = choose_run_dir(root, 8, "", nobody);
  EXPECT_EQ(d.path, (t.path() / "run-0000000000000008").string());
  EXPECT_FALSE(d.resume);
  EXPECT_NE(d.note.find("holds another run"), std::string::npos) << d.note;
  // ... and when it restarts, it resumes there.
  manifest_of(d.path, 8, 1);
  const auto again = choose_run_dir(root, 8, "", nobody);
  EXPECT_EQ(again.path, d.path);
  EXPECT_TRUE(again.resume);
}

TEST(RunDir, ALiveRunKeepsTheRootToItself) {
  TempDir t;
  const std::string root = t.path().string();
  const auto d = choose_run_dir(root, 9, "", [&](const std::string& p) { return p == root; });
  EXPECT_EQ(d.path, (t.path() / "run-0000000000000009").string());
  EXPECT_NE(d.note.find("in use"), std::string::npos) << d.note;
}

TEST(RunDir, EmptyAndOldManifests) {
  TempDir t;
  // An idle server's empty manifest holds no run.
  manifest_of(t.path() / "a", std::nullopt, 0);
  EXPECT_EQ(choose_run_dir((t.path() / "a").string(), 1, "", nobody).path, (t.path() / "a").string());
  // An old manifest (no run line) with frames holds a run that is not this one.
  fs::create_directories(t.path() / "b");
  std::ofstream(t.path() / "b" / "manifest.tsv") << "# frame\tstep\tfiles\tbytes\n0\t50\t2\t1234\n";
  EXPECT_EQ(choose_run_dir((t.path() / "b").string(), 1, "", nobody).path,
            (t.path() / "b" / "run-0000000000000001").string());
}

TEST(RunDir, FilenameNamesTheDirectoryAndFallsBackLikeTheRoot) {
  TempDir t;
  const std::string root = t.path().string();
  auto d = choose_run_dir(root, 1, "/cases/canal", nobody);
  EXPECT_EQ(d.path, (t.path() / "cases/canal").string());
  EXPECT_EQ(d.note, "");
  manifest_of(d.path, 1, 1);
  d = choose_run_dir(root, 2, "/cases/canal", nobody);  // the same case again, another run
  EXPECT_EQ(d.path, (t.path() / "cases/canal/run-0000000000000002").string());
  d = choose_run_dir(root, 3, "../../etc", nobody);  // refused: the derived name, and the reason
  EXPECT_EQ(d.path, root);
  EXPECT_NE(d.note.find("'..' component"), std::string::npos) << d.note;
  EXPECT_NE(d.note.find("instead"), std::string::npos) << d.note;
}
