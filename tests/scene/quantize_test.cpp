// Quantization: exact df3 bytes, clamping, NaN and infinities, rounding at half codes, error bound.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "povstream/scene/df3.hpp"

#ifdef __linux__
#include <sys/mman.h>
#include <unistd.h>
#endif

namespace povstream::scene {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
const double kNaN = std::numeric_limits<double>::quiet_NaN();

template <typename T>
std::vector<std::uint8_t> quantize(const Quantizer& q, const std::vector<T>& v,
                                   QuantizeStats* stats = nullptr) {
  std::vector<std::uint8_t> out(v.size() * std::size_t(q.precision()) + 1, 0xAB);  // +1: no overrun
  const auto s =
      q.run(v.data(), sizeof(T) == 4 ? ValueType::Float32 : ValueType::Float64, v.size(), out.data());
  EXPECT_EQ(out.back(), 0xAB) << "wrote past the end";
  out.pop_back();
  if (stats) *stats = s;
  return out;
}

std::vector<std::uint32_t> codes(const std::vector<std::uint8_t>& bytes, int p) {
  std::vector<std::uint32_t> c(bytes.size() / std::size_t(p));
  for (std::size_t i = 0; i < c.size(); ++i)
    for (int b = 0; b < p; ++b) c[i] = (c[i] << 8) | bytes[i * std::size_t(p) + std::size_t(b)];
  return c;
}

// The documented formula with the implementation's scale (2^(8p)-1)/(fmax-fmin), value by value, rounded
// half up exactly.
std::uint32_t reference(double v, double lo, double hi, int p) {
  const double mx = p == 4 ? 4294967295.0 : double((1u << (8 * p)) - 1);
  if (v != v) return 0;
  const double c = v < lo ? lo : (v > hi ? hi : v);
  double t = (c - lo) * (mx / (hi - lo));
  t = t < mx ? t : mx;
  const double k = std::floor(t);  // round half up, exactly (t - k is exact)
  return static_cast<std::uint32_t>(t - k >= 0.5 ? k + 1 : k);
}

TEST(Quantizer, ExactBytesOneByte) {
  const Quantizer q(0, 255, 1);
  EXPECT_EQ(q.max_code(), 255u);
  const std::vector<double> v{0, 1, 2.4, 2.5, 2.6, 127, 254.5, 255, 300, -1};
  const std::vector<std::uint8_t> want{0, 1, 2, 3, 3, 127, 255, 255, 255, 0};
  EXPECT_EQ(quantize(q, v), want);
  EXPECT_EQ(quantize(q, std::vector<float>(v.begin(), v.end())), want);
}

TEST(Quantizer, ExactBytesTwoBytesBigEndian) {
  const Quantizer q(0, 65535, 2);
  EXPECT_EQ(q.max_code(), 65535u);
  const std::vector<double> v{0, 1, 258, 0x1234, 0xABCD, 65534.5, 65535, 1e9};
  const std::vector<std::uint8_t> want{0x00, 0x00, 0x00, 0x01, 0x01, 0x02, 0x12, 0x34,
                                       0xAB, 0xCD, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF};
  EXPECT_EQ(quantize(q, v), want);
  EXPECT_EQ(quantize(q, std::vector<float>(v.begin(), v.end())), want);
}

TEST(Quantizer, ExactBytesFourBytesBigEndian) {
  const Quantizer q(0, 4294967295.0, 4);
  EXPECT_EQ(q.max_code(), 0xFFFFFFFFu);
  const std::vector<double> v{0, 1, 0x01020304, 0xDEADBEEF, 2147483647.5, 4294967294.5, 4294967295.0};
  const std::vector<std::uint8_t> want{0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x01, 0x01, 0x02,
                                       0x03, 0x04, 0xDE, 0xAD, 0xBE, 0xEF, 0x80, 0x00, 0x00, 0x00,
                                       0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF};
  EXPECT_EQ(quantize(q, v), want);
  // float32 holds these exactly
  const std::vector<float> f{0.0f, 1.0f, 16777216.0f, 4278190080.0f};
  EXPECT_EQ(quantize(q, f), (std::vector<std::uint8_t>{0, 0, 0, 0, 0, 0, 0, 1, 1, 0, 0, 0, 0xFF, 0, 0, 0}));
}

TEST(Quantizer, ScaledRangeBytes) {
  // Listing 4's range: 0..0.017, one byte.
  const Quantizer q(0.0, 0.017, 1);
  EXPECT_EQ(quantize(q, std::vector<double>{0.0, 0.017, 0.0085, -0.001, 0.02}),
            (std::vector<std::uint8_t>{0, 255, 128, 0, 255}));
  // -1..1: 0 is exactly code 127.5 and rounds up.
  const Quantizer s(-1, 1, 1);
  EXPECT_EQ(quantize(s, std::vector<float>{-1.0f, 0.0f, 1.0f}), (std::vector<std::uint8_t>{0, 128, 255}));
  const Quantizer s2(-1, 1, 2);
  EXPECT_EQ(quantize(s2, std::vector<double>{-1, 0, 1}),
            (std::vector<std::uint8_t>{0, 0, 0x80, 0x00, 0xFF, 0xFF}));
}

TEST(Quantizer, FminIsZeroAndFmaxIsMaxCodeForAnyRange) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1e6, 1e6);
  for (int p : {1, 2, 4}) {
    for (int k = 0; k < 200; ++k) {
      double lo = u(rng), hi = u(rng);
      if (lo > hi) std::swap(lo, hi);
      if (k % 3 == 0) hi = lo + std::ldexp(1.0, -(k % 20));  // narrow ranges too
      if (!(lo < hi)) continue;
      const Quantizer q(lo, hi, p);
      const auto c = codes(quantize(q, std::vector<double>{lo, hi}), p);
      EXPECT_EQ(c[0], 0u) << lo << ".." << hi << " p" << p;
      EXPECT_EQ(c[1], q.max_code()) << lo << ".." << hi << " p" << p;
      EXPECT_EQ(q.decode(0), lo);
      EXPECT_NEAR(q.decode(q.max_code()), hi, 1e-12 * std::fabs(hi) + 1e-300);
    }
  }
}

TEST(Quantizer, ClampsAndCounts) {
  for (int p : {1, 2, 4}) {
    const Quantizer q(10, 20, p);
    QuantizeStats s;
    const auto c =
        codes(quantize(q, std::vector<double>{5, 9.999, 10, 15, 20, 20.001, 1e300, -1e300}, &s), p);
    const auto half = std::uint32_t((std::uint64_t(q.max_code()) + 1) / 2);
    EXPECT_EQ(c, (std::vector<std::uint32_t>{0, 0, 0, half, q.max_code(), q.max_code(), q.max_code(), 0}));
    EXPECT_EQ(s.values, 8u);
    EXPECT_EQ(s.below, 3u);
    EXPECT_EQ(s.above, 2u);
    EXPECT_EQ(s.nan, 0u);
    QuantizeStats f;
    quantize(q, std::vector<float>{5, 9.999f, 10, 15, 20, 20.001f, 3e38f, -3e38f}, &f);
    EXPECT_EQ(f.below, 3u);
    EXPECT_EQ(f.above, 2u);
  }
}

TEST(Quantizer, NanIsZeroAndCounted) {
  for (int p : {1, 2, 4}) {
    const Quantizer q(-5, 5, p);
    QuantizeStats s;
    const auto c = codes(quantize(q, std::vector<double>{kNaN, 5, -kNaN, 0, kNaN}, &s), p);
    EXPECT_EQ(c[0], 0u);
    EXPECT_EQ(c[1], q.max_code());
    EXPECT_EQ(c[2], 0u);
    EXPECT_EQ(c[4], 0u);
    EXPECT_EQ(s.nan, 3u);
    EXPECT_EQ(s.below, 0u);
    EXPECT_EQ(s.above, 0u);
    QuantizeStats f;
    const float fn = std::numeric_limits<float>::quiet_NaN();
    EXPECT_EQ(codes(quantize(q, std::vector<float>{fn, 5.0f, fn}, &f), p),
              (std::vector<std::uint32_t>{0, q.max_code(), 0}));
    EXPECT_EQ(f.nan, 2u);
  }
}

TEST(Quantizer, InfinitiesClampAndCount) {
  for (int p : {1, 2, 4}) {
    const Quantizer q(0, 1, p);
    QuantizeStats s;
    EXPECT_EQ(
        codes(quantize(q, std::vector<double>{kInf, -kInf, 0.5}, &s), p),
        (std::vector<std::uint32_t>{q.max_code(), 0, std::uint32_t((std::uint64_t(q.max_code()) + 1) / 2)}));
    EXPECT_EQ(s.above, 1u);
    EXPECT_EQ(s.below, 1u);
    EXPECT_EQ(s.nan, 0u);
    QuantizeStats f;
    const float fi = std::numeric_limits<float>::infinity();
    EXPECT_EQ(codes(quantize(q, std::vector<float>{fi, -fi}, &f), p),
              (std::vector<std::uint32_t>{q.max_code(), 0}));
    EXPECT_EQ(f.above, 1u);
    EXPECT_EQ(f.below, 1u);
  }
}

TEST(Quantizer, RoundsHalfCodesUp) {
  // With fmax - fmin = 2^(8p)-1 the scale is 1: v = k + 0.5 is exactly half way.
  for (int p : {1, 2, 4}) {
    const double mx = p == 4 ? 4294967295.0 : double((1u << (8 * p)) - 1);
    const Quantizer q(0, mx, p);
    std::vector<double> v;
    std::vector<std::uint32_t> want;
    for (double k : {0.0, 1.0, 2.0, 100.0, mx - 2, mx - 1}) {
      v.push_back(k + 0.5);
      want.push_back(std::uint32_t(k + 1));
      v.push_back(std::nextafter(k + 0.5, 0.0));
      want.push_back(std::uint32_t(k));
    }
    EXPECT_EQ(codes(quantize(q, v), p), want) << "p" << p;
  }
  // Float32 input: 0.5, 1.5, 2.5 on a 0..255 range round up as well (no round-half-even).
  const Quantizer q(0, 255, 1);
  EXPECT_EQ(quantize(q, std::vector<float>{0.5f, 1.5f, 2.5f, 3.5f}), (std::vector<std::uint8_t>{1, 2, 3, 4}));
}

TEST(Quantizer, RoundTripErrorBoundOnRandomData) {
  std::mt19937_64 rng(42);
  for (int p : {1, 2, 4}) {
    for (auto [lo, hi] : {std::pair{0.0, 0.017}, std::pair{0.98, 1.02}, std::pair{-300.0, 1e4}}) {
      const Quantizer q(lo, hi, p);
      std::uniform_real_distribution<double> u(lo, hi);
      std::vector<double> v(20000);
      for (auto& x : v) x = u(rng);
      const auto c = codes(quantize(q, v), p);
      const double bound = (hi - lo) / (2.0 * double(q.max_code()));
      double worst = 0;
      for (std::size_t i = 0; i < v.size(); ++i) worst = std::max(worst, std::fabs(q.decode(c[i]) - v[i]));
      EXPECT_LE(worst, bound * (1 + 1e-9) + 4 * std::numeric_limits<double>::epsilon() * std::fabs(hi))
          << "p" << p << " " << lo << ".." << hi;
      if (p < 4) {
        EXPECT_GT(worst, bound * 0.9);  // the bound is tight (the data fills the range)
      }
    }
  }
}

TEST(Quantizer, MatchesReferenceForAllLengthsAndAlignments) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-0.2, 1.2);
  for (int p : {1, 2, 4}) {
    const Quantizer q(0, 1, p);
    for (std::size_t n : {0u, 1u, 7u, 15u, 16u, 17u, 1023u, 1024u, 1025u, 5000u, 70001u}) {
      std::vector<double> d(n);
      for (auto& x : d) x = u(rng);
      if (n > 3) d[n / 2] = kNaN;
      std::vector<float> f(d.begin(), d.end());
      for (bool f32 : {false, true}) {
        const std::size_t w = f32 ? 4 : 8;
        // copy into a buffer at offsets 0 (aligned) and 1, 3 (misaligned)
        for (std::size_t off : {0u, 1u, 3u}) {
          std::vector<std::uint8_t> buf(n * w + 16);
          std::memcpy(buf.data() + off, f32 ? static_cast<const void*>(f.data()) : d.data(), n * w);
          std::vector<std::uint8_t> out(n * std::size_t(p));
          const auto s =
              q.run(buf.data() + off, f32 ? ValueType::Float32 : ValueType::Float64, n, out.data());
          const auto c = codes(out, p);
          std::uint64_t nan = 0, below = 0, above = 0;
          for (std::size_t i = 0; i < n; ++i) {
            const double v = f32 ? double(f[i]) : d[i];
            ASSERT_EQ(c[i], reference(v, 0, 1, p)) << "p" << p << " n" << n << " i" << i << " v=" << v;
            nan += v != v;
            below += v < 0;
            above += v > 1;
          }
          EXPECT_EQ(s.values, n);
          EXPECT_EQ(s.nan, nan);
          EXPECT_EQ(s.below, below);
          EXPECT_EQ(s.above, above);
        }
      }
    }
  }
}

// The kernels' formula value by value, as the baseline kernel computes it: t2 = (v - lo) * (2 scale) in
// double, clamped to [0, 2 max] (NaN to 0), code (floor(t2) + 1) >> 1. Every kernel must give these bytes.
std::uint32_t kernel_model(double v, const Quantizer& q) {
  const double scale2 = 2.0 * (static_cast<double>(q.max_code()) / (q.hi() - q.lo()));
  const double max2 = 2.0 * static_cast<double>(q.max_code());
  double t2 = (v - q.lo()) * scale2;
  t2 = t2 > 0.0 ? t2 : 0.0;
  t2 = t2 < max2 ? t2 : max2;
  return static_cast<std::uint32_t>((static_cast<std::uint64_t>(t2) + 1) >> 1);
}

// Values at the edges of the formula for the range lo..hi: the bounds and their neighbours (in double and
// float), half codes and their neighbours, t2 beyond 2^31, 2^32 and 2^64, zeros, denormals, huge values,
// infinities and NaNs.
std::vector<double> adversarial_values(const Quantizer& q) {
  const double lo = q.lo(), hi = q.hi(), mx = static_cast<double>(q.max_code());
  const double dmax = std::numeric_limits<double>::max(), fmax = std::numeric_limits<float>::max();
  std::vector<double> v{0.0,
                        -0.0,
                        kInf,
                        -kInf,
                        kNaN,
                        -kNaN,
                        std::numeric_limits<double>::signaling_NaN(),
                        std::numeric_limits<double>::denorm_min(),
                        -std::numeric_limits<double>::denorm_min(),
                        std::numeric_limits<float>::denorm_min(),
                        -std::numeric_limits<float>::denorm_min(),
                        std::numeric_limits<double>::min(),
                        dmax,
                        -dmax,
                        fmax,
                        -fmax,
                        1e30,
                        -1e30};
  for (double b : {lo, hi}) {
    v.push_back(b);
    v.push_back(std::nextafter(b, kInf));
    v.push_back(std::nextafter(b, -kInf));
    const float f = static_cast<float>(b);
    v.push_back(f);
    v.push_back(std::nextafter(f, std::numeric_limits<float>::infinity()));
    v.push_back(std::nextafter(f, -std::numeric_limits<float>::infinity()));
  }
  const double w = hi - lo;
  for (double code : {0.0, 1.0, 2.0, 127.0, mx / 2, mx - 2, mx - 1}) {
    const double half = lo + (code + 0.5) * (w / mx);
    v.push_back(half);
    v.push_back(std::nextafter(half, kInf));
    v.push_back(std::nextafter(half, -kInf));
    v.push_back(static_cast<float>(half));
  }
  // t2 = (v - lo) * 2 scale at and around 2^31, 2^32, 2^33 and 2^64 (the kernels' integer conversions)
  for (double t2 : {0x1p31, 0x1p32, 0x1p33, 0x1p64, 0x1p65})
    for (double f : {0.999999, 1.0, 1.000001}) v.push_back(lo + t2 * f * w / (2 * mx));
  return v;
}

TEST(Quantizer, AllKernelsGiveTheBaselineBytesOnAdversarialInput) {
  // Runs under each POVSTREAM_QUANTIZER_ISA (see tests/scene/CMakeLists.txt): every kernel against the
  // baseline kernel's formula, for every length 0..70 (all vector tails) and longer, at misaligned dst.
  std::mt19937_64 rng(2024);
  // (ranges wholly above and below 0 too: the lanes past a tail must not be counted as zeros)
  const std::vector<std::pair<double, double>> ranges{
      {0, 1},      {0, 255}, {-1, 3}, {0.1, 0.3}, {-1e-200, 1e-200}, {1e6, 1e6 + 1e-6},
      {-5e9, 5e9}, {2, 5},   {-3, -1}};
  for (int p : {1, 2, 4}) {
    for (auto [lo, hi] : ranges) {
      const Quantizer q(lo, hi, p);
      const std::vector<double> pool = adversarial_values(q);
      std::uniform_int_distribution<std::size_t> pick(0, pool.size() - 1);
      std::uniform_real_distribution<double> u(lo - 0.1 * (hi - lo), hi + 0.1 * (hi - lo));
      std::vector<std::size_t> lengths;
      for (std::size_t n = 0; n <= 70; ++n) lengths.push_back(n);
      for (std::size_t n : {1023u, 1024u, 1025u, 4097u, 10000u}) lengths.push_back(n);
      for (std::size_t n : lengths) {
        std::vector<double> d(n);
        for (std::size_t i = 0; i < n; ++i) d[i] = rng() % 2 ? pool[pick(rng)] : u(rng);
        if (n == pool.size() + 5) std::copy(pool.begin(), pool.end(), d.begin());
        std::vector<float> f(d.begin(), d.end());
        for (bool f32 : {false, true}) {
          const std::size_t off = n % 4;  // dst offsets 0..3
          std::vector<std::uint8_t> out(n * std::size_t(p) + off + 1, 0xAB);
          const auto s = q.run(f32 ? static_cast<const void*>(f.data()) : d.data(),
                               f32 ? ValueType::Float32 : ValueType::Float64, n, out.data() + off);
          ASSERT_EQ(out.back(), 0xAB) << "wrote past the end";
          for (std::size_t i = 0; i < off; ++i) ASSERT_EQ(out[i], 0xAB) << "wrote before the start";
          const auto c = codes(std::vector<std::uint8_t>(out.begin() + long(off), out.end() - 1), p);
          std::uint64_t nan = 0, below = 0, above = 0;
          for (std::size_t i = 0; i < n; ++i) {
            const double v = f32 ? double(f[i]) : d[i];
            ASSERT_EQ(c[i], kernel_model(v, q)) << "p" << p << " " << lo << ".." << hi << " n" << n << " i"
                                                << i << (f32 ? " f32" : " f64") << " v=" << v;
            nan += v != v;
            below += v < lo;
            above += v > hi;
          }
          EXPECT_EQ(s.values, n);
          EXPECT_EQ(s.nan, nan) << "p" << p << " n" << n;
          EXPECT_EQ(s.below, below) << "p" << p << " n" << n;
          EXPECT_EQ(s.above, above) << "p" << p << " n" << n;
        }
      }
    }
  }
}

#ifdef __linux__
// Input and output that end right before an inaccessible page: a kernel reading or writing past either end
// (e.g. a vector tail without masks) crashes.
TEST(Quantizer, TouchesNoByteBeyondInputOrOutput) {
  const std::size_t page = std::size_t(sysconf(_SC_PAGESIZE));
  auto guarded = [&](std::size_t bytes) {  // `bytes` ending at a PROT_NONE page
    const std::size_t span = (bytes + page - 1) / page * page;
    void* m = mmap(nullptr, span + page, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    EXPECT_NE(m, MAP_FAILED);
    EXPECT_EQ(mprotect(static_cast<std::uint8_t*>(m) + span, page, PROT_NONE), 0);
    return std::pair{m, static_cast<std::uint8_t*>(m) + span - bytes};
  };
  for (int p : {1, 2, 4}) {
    const Quantizer q(0, 1, p);
    for (bool f32 : {false, true}) {
      const std::size_t w = f32 ? 4 : 8;
      for (std::size_t n = 1; n <= 40; ++n) {
        auto [in_map, in] = guarded(n * w);
        auto [out_map, out] = guarded(n * std::size_t(p));
        for (std::size_t i = 0; i < n; ++i) {
          const double v = double(i % 7) / 6.0;
          if (f32) {
            const float f = float(v);
            std::memcpy(in + i * w, &f, w);
          } else {
            std::memcpy(in + i * w, &v, w);
          }
        }
        const auto s = q.run(in, f32 ? ValueType::Float32 : ValueType::Float64, n, out);
        EXPECT_EQ(s.values, n);
        const auto c = codes(std::vector<std::uint8_t>(out, out + n * std::size_t(p)), p);
        for (std::size_t i = 0; i < n; ++i) {
          const double v = double(i % 7) / 6.0;
          ASSERT_EQ(c[i], kernel_model(f32 ? double(float(v)) : v, q)) << "p" << p << " n" << n << " i" << i;
        }
        munmap(in_map, (n * w + page - 1) / page * page + page);
        munmap(out_map, (n * std::size_t(p) + page - 1) / page * page + page);
      }
    }
  }
}
#endif

TEST(Quantizer, FloatThresholdsCountLikeDoubleComparisons) {
  // fmin/fmax that float32 cannot represent: v < 0.1 must be decided in double.
  const Quantizer q(0.1, 0.3, 1);
  const float below = std::nextafter(0.1f, 0.0f);  // < 0.1 in double?
  std::vector<float> v{0.1f, below, 0.3f, std::nextafter(0.3f, 1.0f)};
  QuantizeStats s;
  quantize(q, v, &s);
  std::uint64_t want_below = 0, want_above = 0;
  for (float x : v) {
    want_below += double(x) < 0.1;
    want_above += double(x) > 0.3;
  }
  EXPECT_EQ(s.below, want_below);
  EXPECT_EQ(s.above, want_above);
}

TEST(Quantizer, RunBoxPlacesRowsLikeRunPerRow) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-0.1, 1.1);
  for (int p : {1, 2, 4}) {
    const Quantizer q(0, 1, p);
    for (std::array<int, 3> size : {std::array<int, 3>{3, 4, 5}, std::array<int, 3>{50, 7, 3},
                                    std::array<int, 3>{5000, 2, 2}, std::array<int, 3>{1, 1, 1}}) {
      const std::size_t n = std::size_t(size[0]) * std::size_t(size[1]) * std::size_t(size[2]);
      std::vector<float> v(n);
      for (auto& x : v) x = float(u(rng));
      v[n / 2] = std::numeric_limits<float>::quiet_NaN();
      // into a volume with 3 extra voxels per row and 2 extra rows per slice, at offset (1, 1, 0)
      const std::size_t row = (std::size_t(size[0]) + 3) * std::size_t(p);
      const std::size_t slice = row * (std::size_t(size[1]) + 2);
      const std::size_t offset = row + std::size_t(p);
      std::vector<std::uint8_t> got(slice * std::size_t(size[2]) + 8, 0xEE), want = got;
      const auto s = q.run_box(v.data(), ValueType::Float32, size, got.data() + offset, row, slice);
      QuantizeStats w;
      for (int z = 0; z < size[2]; ++z)
        for (int y = 0; y < size[1]; ++y)
          w += q.run(
              v.data() + (std::size_t(z) * std::size_t(size[1]) + std::size_t(y)) * std::size_t(size[0]),
              ValueType::Float32, std::size_t(size[0]),
              want.data() + offset + std::size_t(z) * slice + std::size_t(y) * row);
      EXPECT_EQ(got, want) << "p" << p << " " << size[0] << "x" << size[1] << "x" << size[2];
      EXPECT_EQ(s.values, w.values);
      EXPECT_EQ(s.nan, 1u);
      EXPECT_EQ(s.below, w.below);
      EXPECT_EQ(s.above, w.above);
    }
    // contiguous strides: the same as one run()
    std::vector<double> d(60, 0.25);
    std::vector<std::uint8_t> a(60 * std::size_t(p)), b(a.size());
    q.run_box(d.data(), ValueType::Float64, {5, 4, 3}, a.data(), 5 * std::size_t(p), 20 * std::size_t(p));
    q.run(d.data(), ValueType::Float64, 60, b.data());
    EXPECT_EQ(a, b);
  }
}

TEST(Quantizer, RejectsBadParameters) {
  EXPECT_THROW(Quantizer(0, 1, 3), std::invalid_argument);
  EXPECT_THROW(Quantizer(0, 1, 0), std::invalid_argument);
  EXPECT_THROW(Quantizer(1, 1, 1), std::invalid_argument);
  EXPECT_THROW(Quantizer(2, 1, 1), std::invalid_argument);
  EXPECT_THROW(Quantizer(kNaN, 1, 1), std::invalid_argument);
  EXPECT_THROW(Quantizer(0, kInf, 1), std::invalid_argument);
  EXPECT_THROW(Quantizer(-1e308, 1e308, 1), std::invalid_argument);  // width overflows
  EXPECT_NO_THROW(Quantizer(0, 1, 4));
}

// The kernel the quantizer must pick on this CPU for POVSTREAM_QUANTIZER_ISA (unset: the best one), worked
// out here from the CPU's own flags; empty if the CPU cannot run the requested kernel.
std::string expected_isa(const std::string& want) {
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)  // as scene/src/quantize.cpp dispatches
  __builtin_cpu_init();
  const bool avx512 = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
                      __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl");
  const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
  const bool avx512 = false, avx2 = false;
#endif
  if (want == "baseline") return "baseline";
  if (want == "avx2") return avx2 ? "avx2" : "";
  if (want == "avx512") return avx512 ? "avx512" : "";
  return avx512 ? "avx512" : avx2 ? "avx2" : "baseline";
}

// Under each POVSTREAM_QUANTIZER_ISA of tests/scene/CMakeLists.txt, the kernel that ran the other tests of
// that run is the one asked for: otherwise the lower kernels would silently go untested.
TEST(Quantizer, UsesTheRequestedInstructionSet) {
  const char* env = std::getenv("POVSTREAM_QUANTIZER_ISA");
  const std::string want = env ? env : "";
  const std::string expected = expected_isa(want);
  if (expected.empty()) GTEST_SKIP() << "this CPU cannot run the " << want << " kernels";
  const std::string isa = quantizer_isa();
  std::cout << "[          ] quantizer kernels: " << isa << "\n";
  EXPECT_EQ(isa, expected) << "POVSTREAM_QUANTIZER_ISA=" << want;
}

TEST(Quantizer, ValueSize) {
  EXPECT_EQ(value_size(ValueType::Float32), 4u);
  EXPECT_EQ(value_size(ValueType::Float64), 8u);
  QuantizeStats a, b;
  a.values = 1;
  a.nan = 2;
  b.values = 10;
  b.below = 3;
  b.above = 4;
  a += b;
  EXPECT_EQ(a.values, 11u);
  EXPECT_EQ(a.nan, 2u);
  EXPECT_EQ(a.below, 3u);
  EXPECT_EQ(a.above, 4u);
}

// --- the tricubic headroom (interpolation 2) ---------------------------------------------------------------

// POV-Ray 3.7's intp3() (source/core/material/pattern.cpp), in float like POV-Ray, and its tricubic
// density_file lookup of a 4x4x4 neighbourhood at fractions t (z first, then y, then x, as POV-Ray does).
float intp3(float t, float fa, float fb, float fc, float fd) {
  const float b = (fc - fa) * 0.5f, d = (fd - fb) * 0.5f;
  const float e = 2.0f * (fb - fc) + b + d, f = -3.0f * (fb - fc) - 2.0f * b - d;
  return ((e * t + f) * t + b) * t + fb;
}
double pov_tricubic(const double (&v)[4][4][4], float tx, float ty, float tz) {
  float yz[4][4], x[4];
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      yz[i][j] = intp3(tz, float(v[i][j][0]), float(v[i][j][1]), float(v[i][j][2]), float(v[i][j][3]));
  for (int i = 0; i < 4; ++i) x[i] = intp3(ty, yz[i][0], yz[i][1], yz[i][2], yz[i][3]);
  return intp3(tx, x[0], x[1], x[2], x[3]);
}
// What POV-Ray's pattern returns for an interpolated value: 0 below 0, and the wave's
// fmod(value, 1.00001) (ContinuousPattern::Evaluate, ramp wave, frequency 1).
double pov_pattern_value(double v) {
  if (v < 0) v = 0;
  return std::fmod(v, 1.00001);
}
// The 1-D weights of intp3 on fa, fb, fc, fd at t.
std::array<double, 4> weights(double t) {
  return {(-t * t * t + 2 * t * t - t) / 2, (3 * t * t * t - 5 * t * t + 2) / 2,
          (-3 * t * t * t + 4 * t * t + t) / 2, (t * t * t - t * t) / 2};
}
// The voxels (as POV-Ray reads them, code/max) for which the lookup at t overshoots most: the top code
// where the tensor weight is positive, 0 where it is negative.
void worst_case(std::uint32_t top, std::uint32_t max, double t, double (&v)[4][4][4]) {
  const auto w = weights(t);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k) v[i][j][k] = w[i] * w[j] * w[k] > 0 ? double(top) / double(max) : 0.0;
}

TEST(TricubicHeadroom, TopCodes) {
  for (int p : {1, 2, 4}) {
    const std::uint32_t max = df3_max_code(p);
    EXPECT_EQ(df3_top_code(p, 0), max);
    EXPECT_EQ(df3_top_code(p, 1), max);
    const std::uint64_t top = df3_top_code(p, 2);
    // The largest T with T * 189/128 <= max.
    EXPECT_LE(top * 189, std::uint64_t(max) * 128) << "p" << p;
    EXPECT_GT((top + 1) * 189, std::uint64_t(max) * 128) << "p" << p;
    const DecodeFactor f = densfield_decode_factor(p, 2);
    EXPECT_EQ(f.max_code, max);
    EXPECT_EQ(f.top_code, top);
    EXPECT_FALSE(f.identity());
    EXPECT_TRUE(densfield_decode_factor(p, 1).identity());
    EXPECT_TRUE(densfield_decode_factor(p, 0).identity());
  }
  EXPECT_EQ(df3_top_code(1, 2), 172u);
  EXPECT_EQ(df3_top_code(2, 2), 44383u);
  EXPECT_EQ(df3_top_code(4, 2), 2908760919u);
  EXPECT_THROW(df3_top_code(3, 2), std::invalid_argument);
}

// The bound df3.hpp derives: the positive weights of the 3-D tensor product sum to at most 189/128, at
// t = 1/2 in every axis.
TEST(TricubicHeadroom, PositiveWeightsSumToAtMost189Over128) {
  double worst = 0;
  for (int a = 0; a <= 64; ++a)
    for (int b = 0; b <= 64; ++b)
      for (int c = 0; c <= 64; ++c) {
        const auto wx = weights(a / 64.0), wy = weights(b / 64.0), wz = weights(c / 64.0);
        double pos = 0;
        for (int i = 0; i < 4; ++i)
          for (int j = 0; j < 4; ++j)
            for (int k = 0; k < 4; ++k) pos += std::max(0.0, wx[i] * wy[j] * wz[k]);
        worst = std::max(worst, pos);
      }
  EXPECT_NEAR(worst, 189.0 / 128.0, 1e-12);
}

// POV-Ray's own arithmetic on the worst-case voxels: with codes up to the top code it never wraps; with
// codes up to the largest (no headroom) it wraps to near 0, which is the defect.
TEST(TricubicHeadroom, PovRayLookupNeverWrapsWithTheTopCode) {
  for (int p : {1, 2, 4}) {
    const std::uint32_t max = df3_max_code(p), top = df3_top_code(p, 2);
    for (double t : {0.5, 0.25, 0.4, 0.6, 0.75}) {
      double v[4][4][4];
      worst_case(top, max, t, v);
      const double got = pov_tricubic(v, float(t), float(t), float(t));
      EXPECT_LT(got, 1.00001) << "p" << p << " t " << t;
      EXPECT_EQ(pov_pattern_value(got), got) << "p" << p << " t " << t;
      worst_case(max, max, t, v);
      const double wrapped = pov_tricubic(v, float(t), float(t), float(t));
      EXPECT_GT(wrapped, 1.00001) << "without headroom the worst case overshoots";
      EXPECT_LT(pov_pattern_value(wrapped), 0.5) << "and POV-Ray wraps it around";
    }
    // Random voxels of 0..top anywhere in the cell: never past 1.
    std::mt19937 rng(40 + p);
    std::uniform_int_distribution<std::uint32_t> code(0, top);
    std::uniform_real_distribution<float> u(0, 1);
    double hi = 0;
    for (int n = 0; n < 20000; ++n) {
      double v[4][4][4];
      for (auto& a : v)
        for (auto& b : a)
          for (auto& c : b)
            c = (code(rng) & 1u) ? double(top) / double(max) : double(code(rng)) / double(max);
      hi = std::max(hi, pov_tricubic(v, u(rng), u(rng), u(rng)));
    }
    EXPECT_LT(hi, 1.00001) << "p" << p;
  }
}

TEST(TricubicHeadroom, QuantizesIntoTheTopCodeAndDecodesBack) {
  for (int p : {1, 2, 4}) {
    const double lo = -1, hi = 1;
    const Quantizer q(lo, hi, p, 2), plain(lo, hi, p, 0);
    EXPECT_EQ(q.max_code(), df3_max_code(p));
    EXPECT_EQ(q.top_code(), df3_top_code(p, 2));
    EXPECT_EQ(plain.top_code(), plain.max_code());
    EXPECT_DOUBLE_EQ(q.error_bound(), (hi - lo) / (2.0 * double(q.top_code())));
    // fmin, fmax, beyond both (clamped to 0 and the top code, counted), NaN, infinities.
    const std::vector<double> edge{lo, hi, 5.0, -5.0, kNaN, kInf, -kInf, 0.0};
    QuantizeStats st;
    const auto c = codes(quantize(q, edge, &st), p);
    const std::uint32_t top = q.top_code();
    EXPECT_EQ(c, (std::vector<std::uint32_t>{0, top, top, 0, 0, top, 0, std::uint32_t((top + 1) / 2)}))
        << "p" << p;
    EXPECT_EQ(st.above, 2u);
    EXPECT_EQ(st.below, 2u);
    EXPECT_EQ(st.nan, 1u);
    EXPECT_DOUBLE_EQ(q.decode(top), hi);
    EXPECT_DOUBLE_EQ(q.decode(0), lo);
    // Random values (float and double, every length that takes a vector and a scalar tail): the decode
    // of the access function, POV-Ray's code/max times max/top, is within the (new) bound, and the
    // codes are what the documented formula with scale top/(hi-lo) gives.
    std::mt19937 rng(7 + p);
    std::uniform_real_distribution<double> u(-1.2, 1.2);
    std::vector<double> v(1037);
    for (auto& x : v) x = u(rng);
    std::vector<float> vf(v.begin(), v.end());
    const auto cd = codes(quantize(q, v), p), cf = codes(quantize(q, vf), p);
    const DecodeFactor f = densfield_decode_factor(p, 2);
    for (std::size_t i = 0; i < v.size(); ++i) {
      for (const auto& [x, code] : {std::pair<double, std::uint32_t>{v[i], cd[i]}, {double(vf[i]), cf[i]}}) {
        ASSERT_LE(code, top);
        const double cl = std::min(std::max(x, lo), hi);
        double t = (cl - lo) * (double(top) / (hi - lo));
        const double k = std::floor(t);
        EXPECT_EQ(code, std::uint32_t(t - k >= 0.5 ? k + 1 : k)) << x << " p" << p;
        // The scene's decode: lo + (code/max) * (max/top) * (hi - lo).
        const double scene =
            lo + double(code) / double(f.max_code) * (double(f.max_code) / double(f.top_code)) * (hi - lo);
        EXPECT_LE(std::fabs(scene - cl), q.error_bound() * (1 + 1e-9)) << x << " p" << p;
        EXPECT_NEAR(q.decode(code), scene, 1e-15);
      }
    }
  }
}

// Interpolation 0 and 1 give exactly the bytes of the quantizer without headroom.
TEST(TricubicHeadroom, InterpolationZeroAndOneAreUnchanged) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-0.2, 1.2);
  std::vector<double> v(777);
  for (auto& x : v) x = u(rng);
  for (int p : {1, 2, 4}) {
    const auto want = quantize(Quantizer(0, 1, p), v);
    for (int i : {0, 1}) {
      EXPECT_EQ(quantize(Quantizer(0, 1, p, i), v), want) << "p" << p << " interpolation " << i;
      EXPECT_EQ(codes(want, p), codes(quantize(Quantizer(0, 1, p, i), v), p));
    }
    const auto c = codes(want, p);
    for (std::size_t n = 0; n < v.size(); ++n) ASSERT_EQ(c[n], reference(v[n], 0, 1, p)) << n;
  }
}

}  // namespace
}  // namespace povstream::scene
