// `povstream mesh`, the real program: the same bytes as mesh2_sdl(extract(...)) for the same raw volume,
// exit codes 0 / 1 / 2 and messages that name the cause.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "check.hpp"
#include "fields.hpp"

namespace povstream::mesh {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class MeshCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("povstream_mesh_cli_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  template <class T>
  fs::path raw(const std::string& name, const std::vector<T>& v) {
    std::ofstream(dir_ / name, std::ios::binary)
        .write(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
    return dir_ / name;
  }
  // Runs `povstream mesh ARGS`; returns the exit code, output in out_.
  int run(const std::string& args) {
    const std::string cmd =
        "cd '" + dir_.string() + "' && '" POVSTREAM_EXE "' mesh " + args + " > out.txt 2>&1";
    const int status = std::system(cmd.c_str());
    out_ = slurp(dir_ / "out.txt");
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  fs::path dir_;
  std::string out_;
};

TEST_F(MeshCli, WritesTheSameBytesAsTheLibraryForF32AndF64) {
  const std::array<int, 3> d{21, 17, 13};
  const auto fill = test::sphere_fill(d, {10.2, 8.9, 6.1}, 5.5);
  std::vector<float> f(fill.begin(), fill.end());
  raw("f.raw", f);
  raw("d.raw", fill);
  ASSERT_EQ(run("--in f.raw --dims 21,17,13 --type f32 --iso 0.5 --out out/f.inc"), 0) << out_;
  EXPECT_NE(out_.find("triangles"), std::string::npos) << out_;
  ASSERT_EQ(run("--in d.raw --dims 21,17,13 --type f64 --out d.inc --threads 2"), 0) << out_;
  ASSERT_EQ(run("--in d.raw --dims 21,17,13 --type f64 --iso 0.3 --normals none --out n.inc"), 0) << out_;
  ExtractOptions o;
  EXPECT_EQ(slurp(dir_ / "out/f.inc"), mesh2_sdl(extract(test::view(f, d), o)));
  EXPECT_EQ(slurp(dir_ / "d.inc"), mesh2_sdl(extract(test::view(fill, d), o)));
  o.iso = 0.3;
  o.normals = NormalSource::None;
  EXPECT_EQ(slurp(dir_ / "n.inc"), mesh2_sdl(extract(test::view(fill, d), o)));
  EXPECT_EQ(slurp(dir_ / "n.inc").find("normal_vectors"), std::string::npos);
}

TEST_F(MeshCli, DigitsSetTheDecimalsWrittenAndTheDefaultIsTheLibrarys) {
  const std::array<int, 3> d{21, 17, 13};
  const auto fill = test::sphere_fill(d, {10.2, 8.9, 6.1}, 5.5);
  raw("d.raw", fill);
  ASSERT_EQ(run("--in d.raw --dims 21,17,13 --type f64 --digits 2 --out two.inc"), 0) << out_;
  ASSERT_EQ(run("--in d.raw --dims 21,17,13 --type f64 --digits 9 --out nine.inc"), 0) << out_;
  const auto m = extract(test::view(fill, d), {});
  EXPECT_EQ(slurp(dir_ / "two.inc"), mesh2_sdl(m, {}, 2));
  EXPECT_EQ(slurp(dir_ / "nine.inc"), mesh2_sdl(m, {}, 9));
  EXPECT_LT(fs::file_size(dir_ / "two.inc"), fs::file_size(dir_ / "nine.inc"));
  ASSERT_EQ(run("--help"), 0);
  EXPECT_NE(out_.find("--digits"), std::string::npos) << out_;
}

TEST_F(MeshCli, EmptyVolumeWritesAnEmptyFileAndSaysSo) {
  raw("z.raw", std::vector<float>(8 * 8 * 8, 0.0f));
  ASSERT_EQ(run("--in z.raw --dims 8,8,8 --out z.inc"), 0) << out_;
  EXPECT_TRUE(fs::exists(dir_ / "z.inc"));
  EXPECT_EQ(fs::file_size(dir_ / "z.inc"), 0u);
  EXPECT_NE(out_.find("no mesh2 written"), std::string::npos) << out_;
}

TEST_F(MeshCli, CountsNonFiniteSamples) {
  std::vector<float> v(4 * 4 * 4, 0.0f);
  v[21] = 1.0f;
  v[3] = std::nanf("");
  v[40] = INFINITY;
  raw("n.raw", v);
  ASSERT_EQ(run("--in n.raw --dims 4,4,4 --out n.inc"), 0) << out_;
  EXPECT_NE(out_.find("8 triangles"), std::string::npos) << out_;
  EXPECT_NE(out_.find("2 non-finite samples as gas"), std::string::npos) << out_;
}

TEST_F(MeshCli, UsageErrorsExitTwoAndNameTheCause) {
  raw("v.raw", std::vector<float>(4 * 4 * 4, 1.0f));
  fs::create_directories(dir_ / "adir");
  const struct {
    std::string args, says;
  } cases[] = {
      {"--in v.raw --dims 4,4,5 --out o.inc", "has 256 bytes; --dims 4,4,5 of f32 needs 320"},
      {"--in v.raw --dims 4,4,4 --type f64 --out o.inc", "needs 512"},
      {"--in v.raw --dims 4,4 --out o.inc", "dims must be X,Y,Z"},
      {"--in v.raw --dims 4,0,4 --out o.inc", "dims must be X,Y,Z"},
      {"--in v.raw --dims 4,4,4 --type f16 --out o.inc", "--type"},
      {"--in v.raw --dims 4,4,4 --iso nan --out o.inc", "--iso"},
      {"--in v.raw --dims 4,4,4 --iso inf --out o.inc", "--iso"},
      {"--in v.raw --dims 4,4,4 --normals sobel --out o.inc", "--normals"},
      {"--in v.raw --dims 4,4,4 --threads 0 --out o.inc", "--threads"},
      {"--in v.raw --dims 4,4,4 --digits 0 --out o.inc", "--digits"},
      {"--in v.raw --dims 4,4,4 --digits 10 --out o.inc", "--digits"},
      {"--in missing.raw --dims 4,4,4 --out o.inc", "missing.raw does not exist"},
      {"--in adir --dims 4,4,4 --out o.inc", "is a directory"},
      {"--in v.raw --dims 4,4,4 --out adir", "adir is a directory"},
      {"--dims 4,4,4 --out o.inc", "--in is required"},
      {"--in v.raw --dims 4,4,4", "--out is required"},
  };
  for (const auto& c : cases) {
    EXPECT_EQ(run(c.args), 2) << c.args << "\n" << out_;
    EXPECT_NE(out_.find(c.says), std::string::npos) << c.args << "\n" << out_;
    EXPECT_FALSE(fs::exists(dir_ / "o.inc")) << c.args;
  }
}

TEST_F(MeshCli, UnwritableOutputExitsOne) {
  raw("v.raw", std::vector<float>(4 * 4 * 4, 1.0f));
  std::ofstream(dir_ / "file") << "x";
  EXPECT_EQ(run("--in v.raw --dims 4,4,4 --out file/o.inc"), 1) << out_;
  EXPECT_NE(out_.find("povstream mesh: error:"), std::string::npos) << out_;
}

TEST_F(MeshCli, HelpExitsZeroAndDescribesTheGeometry) {
  EXPECT_EQ(run("--help"), 0);
  EXPECT_NE(out_.find("centred at i - 0.5"), std::string::npos) << out_;
  EXPECT_NE(out_.find("--normals"), std::string::npos) << out_;
  EXPECT_NE(out_.find("Exit status"), std::string::npos) << out_;
}

}  // namespace
}  // namespace povstream::mesh
