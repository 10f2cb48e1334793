// df3 files: header, atomic writes, validated reads, POV-Ray's own spiral.df3.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <string>

#include "povstream/scene/atomic_file.hpp"
#include "povstream/scene/df3.hpp"
#include "povstream/scene/scene_writer.hpp"
#include "support.hpp"

namespace povstream::scene {
namespace {

using test::read_bytes;
using test::TempDir;
using test::write_bytes;

std::string bytes(std::initializer_list<int> b) {
  std::string s;
  for (int v : b) s += static_cast<char>(v);
  return s;
}

// The message of the runtime_error that f throws ("" if none).
template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(Df3, HeaderIsThreeBigEndianUint16) {
  const auto h = df3_header({50, 50, 5});
  EXPECT_EQ(std::string(h.begin(), h.end()), bytes({0, 50, 0, 50, 0, 5}));
  const auto g = df3_header({258, 1, 65535});
  EXPECT_EQ(std::string(g.begin(), g.end()), bytes({1, 2, 0, 1, 0xFF, 0xFF}));
  EXPECT_THROW(df3_header({0, 1, 1}), std::invalid_argument);
  EXPECT_THROW(df3_header({1, 65536, 1}), std::invalid_argument);
  EXPECT_THROW(df3_header({1, 1, -3}), std::invalid_argument);
}

TEST(Df3, WritesExactBytes) {
  TempDir dir;
  const std::uint8_t v2[] = {0x12, 0x34, 0xFF, 0x00};  // 2x1x1, two bytes per voxel
  write_df3(dir / "a.df3", {2, 1, 1}, 2, v2);
  EXPECT_EQ(read_bytes(dir / "a.df3"), bytes({0, 2, 0, 1, 0, 1, 0x12, 0x34, 0xFF, 0x00}));
  const std::uint8_t v1[] = {7};
  write_df3(dir / "b.df3", {1, 1, 1}, 1, v1);
  EXPECT_EQ(read_bytes(dir / "b.df3"), bytes({0, 1, 0, 1, 0, 1, 7}));
  EXPECT_THROW(write_df3(dir / "c.df3", {1, 1, 1}, 3, v1), std::invalid_argument);
}

TEST(Df3, RoundTripAllPrecisions) {
  TempDir dir;
  for (int p : {1, 2, 4}) {
    const std::array<int, 3> dims{3, 4, 5};
    std::vector<std::uint8_t> vox(3 * 4 * 5 * std::size_t(p));
    for (std::size_t i = 0; i < vox.size(); ++i) vox[i] = std::uint8_t(i * 37 + 11);
    const std::string path = dir / ("p" + std::to_string(p) + ".df3");
    write_df3(path, dims, p, vox.data());
    const Df3 d = read_df3(path);
    EXPECT_EQ(d.dims, dims);
    EXPECT_EQ(d.precision, p);
    EXPECT_EQ(d.voxels, vox);
    // at(x,y,z): x fastest, then y, then z; big-endian
    const std::size_t i = (std::size_t(4) * 4 + 1) * 3 + 2;  // (2,1,4): (z*ny + y)*nx + x
    std::uint32_t want = 0;
    for (int b = 0; b < p; ++b) want = (want << 8) | vox[i * std::size_t(p) + std::size_t(b)];
    EXPECT_EQ(d.at(2, 1, 4), want);
    EXPECT_THROW(d.at(3, 0, 0), std::out_of_range);
  }
}

TEST(Df3, ReadRejectsBadFilesNamingFileAndCause) {
  TempDir dir;
  const std::string missing = dir / "missing.df3";
  std::string e = error_of([&] { read_df3(missing); });
  EXPECT_NE(e.find(missing), std::string::npos) << e;

  write_bytes(dir / "short.df3", bytes({0, 2, 0}));
  e = error_of([&] { read_df3(dir / "short.df3"); });
  EXPECT_NE(e.find(dir / "short.df3"), std::string::npos) << e;
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;

  write_bytes(dir / "trunc.df3", bytes({0, 2, 0, 2, 0, 2, 1, 2, 3, 4, 5}));  // 8 voxels need 8, 16 or 32
  e = error_of([&] { read_df3(dir / "trunc.df3"); });
  EXPECT_NE(e.find(dir / "trunc.df3"), std::string::npos) << e;
  EXPECT_NE(e.find("inconsistent"), std::string::npos) << e;
  EXPECT_NE(e.find("2x2x2"), std::string::npos) << e;
  EXPECT_NE(e.find("has 5"), std::string::npos) << e;

  write_bytes(dir / "odd.df3", bytes({0, 1, 0, 1, 0, 1, 1, 2, 3}));  // 1 voxel, 3 bytes
  EXPECT_NE(error_of([&] { read_df3(dir / "odd.df3"); }).find("inconsistent"), std::string::npos);

  write_bytes(dir / "zero.df3", bytes({0, 0, 0, 1, 0, 1}));
  e = error_of([&] { read_df3(dir / "zero.df3"); });
  EXPECT_NE(e.find("zero dimension"), std::string::npos) << e;
}

TEST(Df3, PovraySpiralRoundTripsByteIdentical) {
  const std::string spiral = POVSTREAM_SPIRAL_DF3;
  if (spiral.empty() || spiral.find("NOTFOUND") != std::string::npos || !std::filesystem::exists(spiral))
    GTEST_SKIP() << "POV-Ray's spiral.df3 is not installed (povray-includes)";
  const Df3 d = read_df3(spiral);
  EXPECT_EQ(d.dims, (std::array<int, 3>{50, 50, 5}));
  EXPECT_EQ(d.precision, 1);
  EXPECT_EQ(d.voxels.size(), 50u * 50u * 5u);
  TempDir dir;
  write_df3(dir / "spiral.df3", d.dims, d.precision, d.voxels.data());
  EXPECT_EQ(read_bytes(dir / "spiral.df3"), read_bytes(spiral));
}

TEST(AtomicFile, CreatesDirectoriesAndLeavesNoTemporaries) {
  TempDir dir;
  const std::uint8_t v[] = {1, 2, 3, 4, 5, 6, 7, 8};
  write_df3(dir / "dat/3/DensField0Patch1_7.df3", {2, 2, 2}, 1, v);
  EXPECT_EQ(read_df3(dir / "dat/3/DensField0Patch1_7.df3").voxels.size(), 8u);
  write_df3(dir / "dat/3/DensField0Patch1_7.df3", {1, 1, 1}, 1, v);  // overwrite
  EXPECT_EQ(read_df3(dir / "dat/3/DensField0Patch1_7.df3").dims, (std::array<int, 3>{1, 1, 1}));
  EXPECT_EQ(test::list_files(dir / "dat/3"), std::vector<std::string>{"DensField0Patch1_7.df3"});
}

TEST(AtomicFile, UncommittedWriteLeavesTargetUntouched) {
  TempDir dir;
  write_bytes(dir / "x.txt", "old");
  {
    AtomicFile f(dir / "x.txt");
    f.write("new", 3);
  }  // no commit
  EXPECT_EQ(read_bytes(dir / "x.txt"), "old");
  EXPECT_EQ(test::list_files(dir.path()), std::vector<std::string>{"x.txt"});
  write_file_atomic(dir / "x.txt", "new", 3);
  EXPECT_EQ(read_bytes(dir / "x.txt"), "new");
}

TEST(AtomicFile, ErrorsNameThePath) {
  TempDir dir;
  write_bytes(dir / "file", "x");
  // a directory below a regular file cannot be created
  const std::string e = error_of([&] { write_file_atomic(dir / "file/sub/y.txt", "y", 1); });
  EXPECT_NE(e.find(dir / "file"), std::string::npos) << e;
  EXPECT_NE(error_of([&] { read_file(dir / "nope"); }).find(dir / "nope"), std::string::npos);
}

TEST(WriteTextAtomic, SkipsUnchangedContent) {
  TempDir dir;
  write_text_atomic(dir.path(), "res/resource0.inc", "#declare A = 1;\n");
  EXPECT_EQ(read_bytes(dir / "res/resource0.inc"), "#declare A = 1;\n");
  struct stat before {};
  ASSERT_EQ(stat((dir / "res/resource0.inc").c_str(), &before), 0);
  write_text_atomic(dir.path(), "res/resource0.inc", "#declare A = 1;\n");
  struct stat same {};
  ASSERT_EQ(stat((dir / "res/resource0.inc").c_str(), &same), 0);
  EXPECT_EQ(before.st_ino, same.st_ino) << "unchanged content must not be rewritten";
  write_text_atomic(dir.path(), "res/resource0.inc", "#declare A = 2;\n");
  EXPECT_EQ(read_bytes(dir / "res/resource0.inc"), "#declare A = 2;\n");
}

}  // namespace
}  // namespace povstream::scene
