// The offline raw -> df3 conversion behind `povstream df3`.
#include "povstream/scene/df3_tool.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "povstream/scene/df3.hpp"
#include "support.hpp"

namespace povstream::scene {
namespace {

using test::TempDir;

// Little-endian bytes of the values (the host is little-endian on every platform we build on; the
// conversion below is explicit anyway).
template <typename T>
std::string little_endian(const std::vector<T>& v) {
  std::string s;
  for (T x : v) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &x, sizeof(T));
#if __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    std::reverse(b, b + sizeof(T));
#endif
    s.append(reinterpret_cast<char*>(b), sizeof(T));
  }
  return s;
}

template <typename T>
void check_conversion(ValueType type, int precision, int interpolation = 0) {
  TempDir dir;
  const std::array<int, 3> dims{4, 3, 2};
  std::vector<T> v(24);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = T(0.98 + 0.04 * (double(i) + 0.5) / 24.0);
  v[5] = std::numeric_limits<T>::quiet_NaN();
  v[6] = T(0.5);  // below
  v[7] = T(2.0);  // above
  v[8] = -std::numeric_limits<T>::infinity();
  test::write_bytes(dir / "in.raw", little_endian(v));

  RawToDf3Options o;
  o.in = dir / "in.raw";
  o.out = dir / "out/field.df3";
  o.dims = dims;
  o.type = type;
  o.lo = 0.98;
  o.hi = 1.02;
  o.precision = precision;
  o.interpolation = interpolation;
  const RawToDf3Stats s = raw_to_df3(o);
  EXPECT_EQ(s.values, 24u);
  EXPECT_EQ(s.nan, 1u);
  EXPECT_EQ(s.below, 2u);
  EXPECT_EQ(s.above, 1u);
  EXPECT_EQ(s.bytes_written, 6u + 24u * unsigned(precision));
  const Quantizer q(0.98, 1.02, precision, interpolation);
  // Interpolation 2: the bound of the tricubic headroom's top code.
  EXPECT_DOUBLE_EQ(s.error_bound, (1.02 - 0.98) / (2.0 * double(df3_top_code(precision, interpolation))));
  EXPECT_LE(s.max_abs_error, s.error_bound * (1 + 1e-9) + 1e-15);
  EXPECT_GT(s.max_abs_error, 0.0);

  // The same bytes as the server's quantizer.
  std::vector<std::uint8_t> want(24 * std::size_t(precision));
  q.run(v.data(), type, v.size(), want.data());
  const Df3 d = read_df3(o.out);
  EXPECT_EQ(d.dims, dims);
  EXPECT_EQ(d.precision, precision);
  EXPECT_EQ(d.voxels, want);
  EXPECT_EQ(d.at(1, 1, 0), 0u);                                      // the NaN (index 5 = x 1, y 1)
  EXPECT_EQ(d.at(3, 1, 0), df3_top_code(precision, interpolation));  // 2.0 (index 7)
  EXPECT_NE(describe(o, s).find("nan 1"), std::string::npos) << describe(o, s);
}

TEST(RawToDf3, Float32AllPrecisions) {
  for (int p : {1, 2, 4}) check_conversion<float>(ValueType::Float32, p);
}

TEST(RawToDf3, Float64AllPrecisions) {
  for (int p : {1, 2, 4}) check_conversion<double>(ValueType::Float64, p);
}

// --interpolation 2: the server's bytes for a DensField with `interpolation 2` (the tricubic headroom).
TEST(RawToDf3, InterpolationTwoLeavesTheTricubicHeadroom) {
  for (int p : {1, 2, 4}) {
    check_conversion<float>(ValueType::Float32, p, 2);
    check_conversion<double>(ValueType::Float64, p, 2);
  }
}

TEST(RawToDf3, LargeVolumeStreamsInChunks) {
  TempDir dir;
  const std::array<int, 3> dims{70, 50, 40};  // 140000 values: several read chunks
  std::vector<float> v(70 * 50 * 40);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = float(std::sin(double(i) * 0.001));
  test::write_bytes(dir / "in.raw", little_endian(v));
  RawToDf3Options o{dir / "in.raw", dir / "out.df3", dims, ValueType::Float32, -1.0, 1.0, 2};
  const auto s = raw_to_df3(o);
  EXPECT_EQ(s.values, v.size());
  std::vector<std::uint8_t> want(v.size() * 2);
  Quantizer(-1, 1, 2).run(v.data(), ValueType::Float32, v.size(), want.data());
  EXPECT_EQ(read_df3(o.out).voxels, want);
}

TEST(RawToDf3, SizeMismatchIsAClearError) {
  TempDir dir;
  test::write_bytes(dir / "in.raw", std::string(1000, '\0'));
  RawToDf3Options o{dir / "in.raw", dir / "out.df3", {10, 10, 10}, ValueType::Float32, 0, 1, 1};
  try {
    raw_to_df3(o);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(dir / "in.raw"), std::string::npos) << m;
    EXPECT_NE(m.find("size 1000 bytes does not match dims 10,10,10 of f32 (expected 4000 bytes)"),
              std::string::npos)
        << m;
  }
  EXPECT_FALSE(std::ifstream(dir / "out.df3").good()) << "no output on error";
  o.in = dir / "missing.raw";
  EXPECT_THROW(raw_to_df3(o), std::runtime_error);
  o.in = dir / "in.raw";
  o.precision = 3;
  EXPECT_THROW(raw_to_df3(o), std::invalid_argument);
}

TEST(RawToDf3, ParsesCommandLineValues) {
  EXPECT_EQ(parse_dims("50,50,5"), (std::array<int, 3>{50, 50, 5}));
  EXPECT_EQ(parse_dims(" 1, 2 ,3"), (std::array<int, 3>{1, 2, 3}));
  for (const char* bad : {"50,50", "50,50,5,1", "0,1,1", "1,x,1", "70000,1,1", "", "1,,1"})
    EXPECT_THROW(parse_dims(bad), std::invalid_argument) << bad;
  EXPECT_EQ(parse_value_type("f32"), ValueType::Float32);
  EXPECT_EQ(parse_value_type("f64"), ValueType::Float64);
  EXPECT_THROW(parse_value_type("f16"), std::invalid_argument);
  EXPECT_EQ(parse_range("0.0..0.017"), (std::array<double, 2>{0.0, 0.017}));
  EXPECT_EQ(parse_range("-1..1e3"), (std::array<double, 2>{-1.0, 1000.0}));
  EXPECT_EQ(parse_range("0.98..1.02"), (std::array<double, 2>{0.98, 1.02}));
  for (const char* bad : {"1", "1..", "..2", "2..1", "1..1", "a..b", "0..inf", "1...2"})
    EXPECT_THROW(parse_range(bad), std::invalid_argument) << bad;
}

}  // namespace
}  // namespace povstream::scene
