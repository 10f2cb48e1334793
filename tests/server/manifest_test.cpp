// manifest.tsv: the run line, ranks, status, files and CRC-32 checksums; round trip, resume, old format.
#include "povstream/server/manifest.hpp"

#include <gtest/gtest.h>
#include <unistd.h>
#include <utime.h>
#include <zlib.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "povstream/test/files.hpp"
#include "povstream/test/temp_dir.hpp"

namespace fs = std::filesystem;
using povstream::server::Manifest;
using povstream::server::ManifestEntry;

using povstream::test::slurp;
using povstream::test::TempDir;

namespace {

ManifestEntry entry(std::uint64_t frame, bool complete) {
  ManifestEntry e;
  e.frame = frame;
  e.step = static_cast<std::int64_t>(frame) * 50 - 7;
  e.ranks = 4;
  e.ranks_heard = complete ? 4 : 3;
  e.complete = complete;
  e.paths = {"dat/DensField0_" + std::to_string(frame) + ".df3",
             "dat/DensField0_" + std::to_string(frame) + ".inc"};
  e.files = 2;
  e.bytes = 1000 + frame;
  e.checksums = {0xdeadbeef, 0x0000abcd};
  return e;
}

}  // namespace

TEST(Manifest, WritesThePinnedFormat) {
  TempDir t;
  Manifest m(t.path().string(), 0x00ab00cd00ef0012ull);
  m.add(entry(3, true));
  m.add(entry(4, false));
  ManifestEntry none;
  none.frame = 5;
  none.step = 250;
  m.add(none);
  EXPECT_EQ(slurp(t.path() / "manifest.tsv"),
            "# povstream manifest: run 00ab00cd00ef0012\n"
            "# frame\tstep\tranks\tstatus\tfiles\tbytes\tchecksums\n"
            "3\t143\t4/4\tcomplete\tdat/DensField0_3.df3,dat/DensField0_3.inc\t1003\tdeadbeef,0000abcd\n"
            "4\t193\t3/4\tincomplete\tdat/DensField0_4.df3,dat/DensField0_4.inc\t1004\tdeadbeef,0000abcd\n"
            "5\t250\t0/0\tcomplete\t-\t0\t-\n");
}

TEST(Manifest, RoundTrip) {
  TempDir t;
  Manifest m(t.path().string(), 42);
  m.add(entry(0, true));
  m.add(entry(7, false));
  const auto f = Manifest::read_file(t.path().string());
  ASSERT_TRUE(f.exists);
  ASSERT_TRUE(f.run);
  EXPECT_EQ(*f.run, 42u);
  ASSERT_EQ(f.entries.size(), 2u);
  const auto& e = f.entries[1];
  EXPECT_EQ(e.frame, 7u);
  EXPECT_EQ(e.step, 343);
  EXPECT_EQ(e.ranks, 4);
  EXPECT_EQ(e.ranks_heard, 3);
  EXPECT_FALSE(e.complete);
  EXPECT_EQ(e.files, 2u);
  EXPECT_EQ(e.paths, entry(7, false).paths);
  EXPECT_EQ(e.checksums, entry(7, false).checksums);
  EXPECT_EQ(e.bytes, 1007u);
  EXPECT_TRUE(f.entries[0].complete);
}

TEST(Manifest, ResumeKeepsEveryEntryAndAppends) {
  TempDir t;
  {
    Manifest m(t.path().string(), 42);
    for (std::uint64_t f = 0; f < 3; ++f) m.add(entry(f, true));
  }
  const std::string before = slurp(t.path() / "manifest.tsv");
  Manifest again(t.path().string(), 42);
  EXPECT_EQ(again.resume().size(), 3u);
  EXPECT_TRUE(again.has(2));
  EXPECT_FALSE(again.has(3));
  again.add(entry(3, false));
  const std::string after = slurp(t.path() / "manifest.tsv");
  // The old lines are kept byte for byte; the new one follows.
  ASSERT_EQ(after.substr(0, before.size()), before);
  EXPECT_EQ(after.substr(before.size()),
            "3\t143\t3/4\tincomplete\tdat/DensField0_3.df3,dat/DensField0_3.inc\t1003\tdeadbeef,0000abcd\n");
}

TEST(Manifest, ReadsTheOldFourColumnFormat) {
  TempDir t;
  std::ofstream(t.path() / "manifest.tsv")
      << "# frame\tstep\tfiles\tbytes\n0\t50\t2\t1234\n1\t100\t2\t1240\n";
  const auto f = Manifest::read_file(t.path().string());
  EXPECT_TRUE(f.exists);
  EXPECT_FALSE(f.run);
  ASSERT_EQ(f.entries.size(), 2u);
  EXPECT_EQ(f.entries[1].frame, 1u);
  EXPECT_EQ(f.entries[1].step, 100);
  EXPECT_EQ(f.entries[1].files, 2u);
  EXPECT_EQ(f.entries[1].bytes, 1240u);
  EXPECT_TRUE(f.entries[1].paths.empty());
  EXPECT_EQ(Manifest::read(t.path().string()).size(), 2u);
  // Resumed and written again, old entries keep what they said (their files unnamed).
  Manifest m(t.path().string(), 9);
  m.resume();
  m.write();
  const auto g = Manifest::read_file(t.path().string());
  ASSERT_EQ(g.entries.size(), 2u);
  EXPECT_EQ(*g.run, 9u);
  EXPECT_EQ(g.entries[0].step, 50);
}

TEST(Manifest, BrokenLinesAreSkippedNotFatal) {
  const auto f = Manifest::parse(
      "# povstream manifest: run zz\n"
      "garbage\n"
      "1\t2\tx/4\tcomplete\t-\t0\t-\n"
      "2\t20\t1/1\tmaybe\t-\t0\t-\n"
      "3\t30\t1/1\tcomplete\ta,b\t0\t12345678\n"  // two files, one checksum
      "4\t40\t1/1\tcomplete\ta\t9\t0badf00d\n");
  EXPECT_FALSE(f.run);
  ASSERT_EQ(f.entries.size(), 1u);
  EXPECT_EQ(f.entries[0].frame, 4u);
  EXPECT_EQ(f.entries[0].checksums[0], 0x0badf00du);
}

TEST(Manifest, ChecksumsAreZlibCrc32) {
  TempDir t;
  const std::string text = "the quick brown fox";
  std::ofstream(t.path() / "f", std::ios::binary) << text;
  const auto expect = static_cast<std::uint32_t>(crc32(
      crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(text.data()), static_cast<uInt>(text.size())));
  EXPECT_EQ(povstream::server::file_crc32((t.path() / "f").string()), expect);
  EXPECT_EQ(povstream::server::text_crc32(text), expect);
  EXPECT_EQ(povstream::server::text_crc32("123456789"), 0xcbf43926u);  // the CRC-32 check value
  EXPECT_THROW(povstream::server::file_crc32((t.path() / "missing").string()), std::runtime_error);
}

// `render DIR --preview` dates each frame by the files its manifest entry lists, not by names in dat/.
TEST(Manifest, WrittenTimeIsTheNewestFileTheEntryLists) {
  TempDir dir;
  const auto touch = [&](const std::string& rel, std::time_t t) {
    fs::create_directories((dir.path() / rel).parent_path());
    std::ofstream(dir.path() / rel) << "x";
    utimbuf u{t, t};
    ASSERT_EQ(utime((dir.path() / rel).c_str(), &u), 0);
  };
  touch("dat/DensField0_3.inc", 1000);
  touch("dat/0/DensField0Patch1_3.df3", 2000);
  touch("dat/DensField0_4.inc", 5000);  // another frame's
  ManifestEntry e = entry(3, true);
  e.paths = {"dat/0/DensField0Patch1_3.df3", "dat/DensField0_3.inc", "dat/gone_3.inc"};
  const auto t = povstream::server::written_time(dir.path().string(), e);
  ASSERT_TRUE(t.has_value());
  EXPECT_EQ(std::chrono::system_clock::to_time_t(*t), 2000);
  e.paths.clear();  // a manifest of an earlier version: no files listed
  EXPECT_FALSE(povstream::server::written_time(dir.path().string(), e).has_value());
}
