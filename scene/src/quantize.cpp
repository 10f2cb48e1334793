// Quantization of float32/float64 values to big-endian df3 voxels (df3.hpp documents the formula).
//
// Speed: values go in blocks through two branch-free loops that the compiler vectorizes:
//   count:   nan += v != v;  below += v < lo;  above += v > hi
//   convert: t = (v - lo) * scale;  t = t > 0 ? t : 0;  t = t < top ? t : top;  q = round_half_up(t)
// with scale = top/(hi-lo), top the code of hi (2^(8p)-1, or less with the tricubic headroom). NaN fails `t >
// 0` and becomes 0. The arithmetic is in double for both input types; float32 input is counted in float lanes
// against float thresholds that give exactly the double comparisons. On x86-64 these loops are compiled for
// AVX2 and the baseline, and an AVX-512 kernel written with intrinsics does both in one pass (bit-identical);
// the best one is picked once at run time.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

#include "povstream/scene/df3.hpp"

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
// GCC 12's AVX-512 intrinsics warn about their own _mm512_undefined_*() (GCC bug 105593).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>
#pragma GCC diagnostic pop
#define POVSTREAM_X86_DISPATCH 1
#define POVSTREAM_AVX512 __attribute__((target("avx512f,avx512bw,avx512dq,avx512vl,prefer-vector-width=512")))
#define POVSTREAM_AVX2 __attribute__((target("avx2,fma")))
#endif
#define POVSTREAM_INLINE inline __attribute__((always_inline))

namespace povstream::scene {

std::size_t value_size(ValueType t) {
  return t == ValueType::Float32 ? 4 : 8;
}

QuantizeStats& QuantizeStats::operator+=(const QuantizeStats& o) {
  values += o.values;
  nan += o.nan;
  below += o.below;
  above += o.above;
  return *this;
}

namespace {

// Values per block: a block's input stays in L1 between the two passes.
constexpr std::size_t kBlock = 1024;

struct Params {
  double lo, hi, scale2, max2;  // twice the scale top/(hi-lo) and twice the top code
  float lo_f, hi_f;             // for float v: (double)v < lo  <=>  v < lo_f,  (double)v > hi  <=>  v > hi_f
};

struct Counts {
  std::uint64_t nan = 0, below = 0, above = 0;
};

// Counting pass in the lanes of the input type (float lanes count 16 values per AVX-512 compare).
template <typename In, typename Acc>
POVSTREAM_INLINE void count(const In* __restrict src, std::size_t n, In lo, In hi, Counts& c) {
  Acc nan = 0, below = 0, above = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const In v = src[i];
    nan += v != v;
    below += v < lo;
    above += v > hi;
  }
  c.nan += nan;
  c.below += below;
  c.above += above;
}

POVSTREAM_INLINE std::uint16_t to_be(std::uint16_t v) {
#if __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
  return static_cast<std::uint16_t>((v << 8) | (v >> 8));
#else
  return v;
#endif
}
POVSTREAM_INLINE std::uint32_t to_be(std::uint32_t v) {
#if __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
  return __builtin_bswap32(v);
#else
  return v;
#endif
}

// Conversion pass: n values -> n big-endian codes of sizeof(OutT) bytes at dst (any alignment).
// Rounding half up exactly: floor(t + 0.5) == (floor(2t) + 1) >> 1, and 2t = (v - lo) * (2 scale) is
// exact where t + 0.5 is not (the largest double below 0.5 plus 0.5 rounds to 1). t2 = 2t is clamped to
// [0, 2 max]; floor(t2) fits int32 for 1- and 2-byte codes. 4-byte codes need 33 bits (AVX2 has no
// double->uint64 conversion): floor(t2) from the magic-number rounding r = (t2 + 2^52) - 2^52, minus 1
// where r > t2, on the bits of t2 + 2^52 (whose low bits are r).
// (Without SSSE3/SSE4, i.e. the SSE2 baseline, GCC leaves the 4-byte loop scalar: bswap32 and the 64->32 bit
// narrowing have no SSE2 vector form. Every x86-64 CPU since ~2013 takes the AVX2 or AVX-512 kernel.)
template <typename In, typename OutT>
POVSTREAM_INLINE void convert(const In* __restrict src, std::size_t n, std::uint8_t* __restrict dst,
                              double lo, double scale2, double max2) {
  constexpr double kMagic = 4503599627370496.0;  // 2^52
  for (std::size_t i = 0; i < n; ++i) {
    double t2 = (static_cast<double>(src[i]) - lo) * scale2;
    t2 = t2 > 0.0 ? t2 : 0.0;
    t2 = t2 < max2 ? t2 : max2;
    OutT q;
    if constexpr (sizeof(OutT) == 4) {
      const double m = t2 + kMagic;
      std::uint64_t bits;  // unsigned: SSE2 has no arithmetic 64-bit shift
      std::memcpy(&bits, &m, sizeof bits);
      bits -= (m - kMagic) > t2;
      q = static_cast<std::uint32_t>((bits + 1) >> 1);
    } else {
      q = static_cast<OutT>((static_cast<std::int32_t>(t2) + 1) >> 1);
    }
    if constexpr (sizeof(OutT) == 1) {
      dst[i] = q;
    } else {
      q = to_be(q);
      std::memcpy(dst + i * sizeof(OutT), &q, sizeof(OutT));
    }
  }
}

template <typename In>
POVSTREAM_INLINE void count_block(const In* src, std::size_t n, const Params& p, Counts& c) {
  if constexpr (sizeof(In) == 4)
    count<float, std::uint32_t>(src, n, p.lo_f, p.hi_f, c);
  else
    count<double, std::uint64_t>(src, n, p.lo, p.hi, c);
}

template <typename In, typename OutT>
POVSTREAM_INLINE void run_typed(const In* src, std::size_t n, std::uint8_t* dst, const Params& p, Counts& c) {
  for (std::size_t i = 0; i < n; i += kBlock) {
    const std::size_t m = n - i < kBlock ? n - i : kBlock;
    count_block<In>(src + i, m, p, c);
    convert<In, OutT>(src + i, m, dst + i * sizeof(OutT), p.lo, p.scale2, p.max2);
  }
}

// All six (input type, precision) kernels behind one signature.
POVSTREAM_INLINE void run_all(const void* src, bool f32, int precision, std::size_t n, std::uint8_t* dst,
                              const Params& p, Counts& c) {
  const auto* s32 = static_cast<const float*>(src);
  const auto* s64 = static_cast<const double*>(src);
  switch (precision) {
    case 1:
      f32 ? run_typed<float, std::uint8_t>(s32, n, dst, p, c)
          : run_typed<double, std::uint8_t>(s64, n, dst, p, c);
      break;
    case 2:
      f32 ? run_typed<float, std::uint16_t>(s32, n, dst, p, c)
          : run_typed<double, std::uint16_t>(s64, n, dst, p, c);
      break;
    default:
      f32 ? run_typed<float, std::uint32_t>(s32, n, dst, p, c)
          : run_typed<double, std::uint32_t>(s64, n, dst, p, c);
      break;
  }
}

using Kernel = void (*)(const void*, bool, int, std::size_t, std::uint8_t*, const Params&, Counts&);

void kernel_baseline(const void* s, bool f32, int prec, std::size_t n, std::uint8_t* d, const Params& p,
                     Counts& c) {
  run_all(s, f32, prec, n, d, p, c);
}

#ifdef POVSTREAM_X86_DISPATCH
POVSTREAM_AVX2 void kernel_avx2(const void* s, bool f32, int prec, std::size_t n, std::uint8_t* d,
                                const Params& p, Counts& c) {
  run_all(s, f32, prec, n, d, p, c);
}

// AVX-512: count and convert in one pass, 16 values per step in registers (GCC's vectorization of the two
// loops above is far slower on input in L2: docs/BENCHMARKS.md §3). The counts are popcounts of compare
// masks, on the integer units; the conversions to integers are the 64-bit ones with saturating narrowing
// (the 32-bit double->int conversions have 2/3 of their throughput). The codes are bit-identical to
// convert(): the same double subtraction and multiplication (no FMA), then an exact equivalent of its
// clamping and rounding (codes8).
namespace avx512 {

struct Consts {
  __m512 lo_f, hi_f;      // counting thresholds of float input
  __m512d lo, hi, scale;  // counting thresholds of double input; lo and scale = scale2 / 2
  __m512d top;            // the top code (max2 / 2)
};

// Counts of NaN, below and above: popcounts of the compare masks, on the integer units (masked vector adds
// were slower: the vector units are the bottleneck).
struct Tally {
  std::uint64_t nan = 0, below = 0, above = 0;
};

POVSTREAM_AVX512 POVSTREAM_INLINE void tally(Tally& t, __mmask16 nan, __mmask16 below, __mmask16 above) {
  t.nan += unsigned(__builtin_popcount(unsigned(nan)));
  t.below += unsigned(__builtin_popcount(unsigned(below)));
  t.above += unsigned(__builtin_popcount(unsigned(above)));
}

// 16 values as doubles (a: values 0..7, b: 8..15), counted; only the lanes in k are read and counted.
struct Vals {
  __m512d a, b;
};

template <bool Masked>
POVSTREAM_AVX512 POVSTREAM_INLINE Vals load16(const float* s, __mmask16 k, const Consts& c, Tally& t) {
  const __m512 v = Masked ? _mm512_maskz_loadu_ps(k, s) : _mm512_loadu_ps(s);
  // Counted in float lanes (16 values per compare) against thresholds equivalent to the double ones.
  tally(t, _mm512_mask_cmp_ps_mask(k, v, v, _CMP_UNORD_Q), _mm512_mask_cmp_ps_mask(k, v, c.lo_f, _CMP_LT_OQ),
        _mm512_mask_cmp_ps_mask(k, v, c.hi_f, _CMP_GT_OQ));
  // Widened from memory again: a load is cheaper than extracting the upper half (measured).
  if constexpr (Masked)
    return {_mm512_cvtps_pd(_mm256_maskz_loadu_ps(__mmask8(k), s)),
            _mm512_cvtps_pd(_mm256_maskz_loadu_ps(__mmask8(k >> 8), s + 8))};
  else
    return {_mm512_cvtps_pd(_mm256_loadu_ps(s)), _mm512_cvtps_pd(_mm256_loadu_ps(s + 8))};
}

template <bool Masked>
POVSTREAM_AVX512 POVSTREAM_INLINE Vals load16(const double* s, __mmask16 k, const Consts& c, Tally& t) {
  const __mmask8 ka = __mmask8(k), kb = __mmask8(k >> 8);
  const __m512d a = Masked ? _mm512_maskz_loadu_pd(ka, s) : _mm512_loadu_pd(s);
  const __m512d b = Masked ? _mm512_maskz_loadu_pd(kb, s + 8) : _mm512_loadu_pd(s + 8);
  tally(t, _mm512_mask_cmp_pd_mask(ka, a, a, _CMP_UNORD_Q), _mm512_mask_cmp_pd_mask(ka, a, c.lo, _CMP_LT_OQ),
        _mm512_mask_cmp_pd_mask(ka, a, c.hi, _CMP_GT_OQ));
  tally(t, _mm512_mask_cmp_pd_mask(kb, b, b, _CMP_UNORD_Q), _mm512_mask_cmp_pd_mask(kb, b, c.lo, _CMP_LT_OQ),
        _mm512_mask_cmp_pd_mask(kb, b, c.hi, _CMP_GT_OQ));
  return {a, b};
}

// The codes of 8 values in uint64 lanes, larger than the largest code where it is to be the largest.
// (floor(t2) + 1) >> 1 = floor(t + 1/2) with t = t2 / 2 = (v - lo) * scale (halving commutes with the
// rounding; where t is subnormal or t2 overflows both give the code 0 or the largest). floor(t + 1/2) is
// the floor of t + 1/2 rounded down (the integer below the sum is a double no larger than it), which the
// truncating conversion gives. vmaxpd returns its second operand unless the first compares greater: t = 0
// for NaN and -0 exactly like `t2 > 0 ? t2 : 0`. vminpd clamps t to the top code (an integer, so
// floor(top + 1/2) = top, like `t2 < max2 ? t2 : max2`); without headroom the top code is the largest and
// the clamp gives what the saturating narrowing in store8 gave alone.
POVSTREAM_AVX512 POVSTREAM_INLINE __m512i codes8(__m512d v, const Consts& c) {
  const __m512d t = _mm512_min_pd(
      _mm512_max_pd(_mm512_mul_pd(_mm512_sub_pd(v, c.lo), c.scale), _mm512_setzero_pd()), c.top);
  return _mm512_cvttpd_epu64(
      _mm512_add_round_pd(t, _mm512_set1_pd(0.5), _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC));
}

// Stores 8 codes big-endian at dst (any alignment), saturated to the largest; only the lanes in k when
// Masked.
template <int P, bool Masked>
POVSTREAM_AVX512 POVSTREAM_INLINE void store8(std::uint8_t* dst, __m512i q, __mmask8 k) {
  if constexpr (P == 1) {
    if constexpr (Masked)
      _mm512_mask_cvtusepi64_storeu_epi8(dst, k, q);
    else
      _mm_storel_epi64(reinterpret_cast<__m128i*>(dst), _mm512_cvtusepi64_epi8(q));
  } else if constexpr (P == 2) {
    const __m128i swap = _mm_set_epi8(14, 15, 12, 13, 10, 11, 8, 9, 6, 7, 4, 5, 2, 3, 0, 1);
    const __m128i be = _mm_shuffle_epi8(_mm512_cvtusepi64_epi16(q), swap);
    if constexpr (Masked)
      _mm_mask_storeu_epi16(dst, k, be);
    else
      _mm_storeu_si128(reinterpret_cast<__m128i*>(dst), be);
  } else {
    const __m256i swap = _mm256_set_epi8(12, 13, 14, 15, 8, 9, 10, 11, 4, 5, 6, 7, 0, 1, 2, 3,  //
                                         12, 13, 14, 15, 8, 9, 10, 11, 4, 5, 6, 7, 0, 1, 2, 3);
    const __m256i be = _mm256_shuffle_epi8(_mm512_cvtusepi64_epi32(q), swap);
    if constexpr (Masked)
      _mm256_mask_storeu_epi32(dst, k, be);
    else
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(dst), be);
  }
}

template <typename In, int P, bool Masked>
POVSTREAM_AVX512 POVSTREAM_INLINE void step16(const In* s, std::uint8_t* d, __mmask16 k, const Consts& c,
                                              Tally& t) {
  // Double input from DRAM needs prefetching (into L2) 4 KiB ahead to keep up with memcpy: the hardware
  // prefetchers fall behind (A/B in docs/BENCHMARKS.md §3). For float input it costs more than it gains,
  // and it costs a little on input already in the caches.
  if constexpr (!Masked && sizeof(In) == 8)
    for (std::uintptr_t b = 0; b < 16 * sizeof(In); b += 64)
      _mm_prefetch(reinterpret_cast<const char*>(reinterpret_cast<std::uintptr_t>(s) + b + 4096),
                   _MM_HINT_T1);
  const Vals v = load16<Masked>(s, k, c, t);
  store8<P, Masked>(d, codes8(v.a, c), __mmask8(k));
  store8<P, Masked>(d + 8 * P, codes8(v.b, c), __mmask8(k >> 8));
}

template <typename In, int P>
POVSTREAM_AVX512 void run_fused(const In* src, std::size_t n, std::uint8_t* dst, const Params& p, Counts& c) {
  const Consts k{_mm512_set1_ps(p.lo_f), _mm512_set1_ps(p.hi_f),         _mm512_set1_pd(p.lo),
                 _mm512_set1_pd(p.hi),   _mm512_set1_pd(0.5 * p.scale2), _mm512_set1_pd(0.5 * p.max2)};
  Tally t;
  std::size_t i = 0;
  for (; i + 16 <= n; i += 16) step16<In, P, false>(src + i, dst + i * P, __mmask16(0xFFFF), k, t);
  if (i < n) step16<In, P, true>(src + i, dst + i * P, __mmask16((1u << (n - i)) - 1), k, t);
  c.nan += t.nan;
  c.below += t.below;
  c.above += t.above;
}

}  // namespace avx512

POVSTREAM_AVX512 void kernel_avx512(const void* s, bool f32, int prec, std::size_t n, std::uint8_t* d,
                                    const Params& p, Counts& c) {
  const auto* s32 = static_cast<const float*>(s);
  const auto* s64 = static_cast<const double*>(s);
  switch (prec) {
    case 1:
      f32 ? avx512::run_fused<float, 1>(s32, n, d, p, c) : avx512::run_fused<double, 1>(s64, n, d, p, c);
      break;
    case 2:
      f32 ? avx512::run_fused<float, 2>(s32, n, d, p, c) : avx512::run_fused<double, 2>(s64, n, d, p, c);
      break;
    default:
      f32 ? avx512::run_fused<float, 4>(s32, n, d, p, c) : avx512::run_fused<double, 4>(s64, n, d, p, c);
      break;
  }
}
#endif

struct PickedKernel {
  Kernel fn;
  const char* isa;
};

// The best kernel the CPU supports; POVSTREAM_QUANTIZER_ISA=baseline|avx2|avx512 asks for a lower one
// (tests and benchmarks of the other code paths). An unsupported request falls back to the best.
PickedKernel pick_kernel() {
  const char* want = std::getenv("POVSTREAM_QUANTIZER_ISA");
  const std::string w = want ? want : "";
  if (w == "baseline") return {kernel_baseline, "baseline"};
#ifdef POVSTREAM_X86_DISPATCH
  __builtin_cpu_init();
  const bool avx512 = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
                      __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl");
  const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  if (avx2 && w == "avx2") return {kernel_avx2, "avx2"};
  if (avx512) return {kernel_avx512, "avx512"};
  if (avx2) return {kernel_avx2, "avx2"};
#endif
  return {kernel_baseline, "baseline"};
}

const PickedKernel& picked() {
  static const PickedKernel k = pick_kernel();  // once, on first use (no static initialization order issue)
  return k;
}

// The smallest float f with (double)f >= d, and the largest float f with (double)f <= d.
float float_at_or_above(double d) {
  float f = static_cast<float>(d);
  if (static_cast<double>(f) < d) f = std::nextafter(f, std::numeric_limits<float>::infinity());
  return f;
}
float float_at_or_below(double d) {
  float f = static_cast<float>(d);
  if (static_cast<double>(f) > d) f = std::nextafter(f, -std::numeric_limits<float>::infinity());
  return f;
}

}  // namespace

std::uint32_t df3_max_code(int precision) {
  if (precision != 1 && precision != 2 && precision != 4)
    throw std::invalid_argument("df3 precision must be 1, 2 or 4 bytes, not " + std::to_string(precision));
  return precision == 4 ? 0xFFFFFFFFu : (1u << (8 * precision)) - 1u;
}

std::uint32_t df3_top_code(int precision, int interpolation) {
  const std::uint32_t max = df3_max_code(precision);
  if (interpolation != 2) return max;
  // Tricubic: the largest T with T * 189/128 <= max (df3.hpp derives 189/128).
  return static_cast<std::uint32_t>(std::uint64_t(max) * 128u / 189u);
}

DecodeFactor densfield_decode_factor(int precision, int interpolation) {
  return {df3_max_code(precision), df3_top_code(precision, interpolation)};
}

Quantizer::Quantizer(double lo, double hi, int precision, int interpolation)
    : lo_(lo), hi_(hi), precision_(precision) {
  max_code_ = df3_max_code(precision);  // validates the precision
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi))
    throw std::invalid_argument("df3 range must be finite with lo < hi, not " + std::to_string(lo) + ".." +
                                std::to_string(hi));
  top_code_ = df3_top_code(precision, interpolation);
  const double width = hi - lo;
  scale_ = static_cast<double>(top_code_) / width;
  if (!std::isfinite(width) || !std::isfinite(2.0 * scale_))
    throw std::invalid_argument("df3 range " + std::to_string(lo) + ".." + std::to_string(hi) +
                                " is too wide or too narrow to quantize");
  lo_f_ = float_at_or_above(lo);
  hi_f_ = float_at_or_below(hi);
}

QuantizeStats Quantizer::run(const void* src, ValueType type, std::size_t n, std::uint8_t* dst) const {
  const Params p{lo_, hi_, 2.0 * scale_, 2.0 * static_cast<double>(top_code_), lo_f_, hi_f_};
  const Kernel kernel = picked().fn;
  Counts c;
  const bool f32 = type == ValueType::Float32;
  const std::size_t vs = value_size(type);
  if (reinterpret_cast<std::uintptr_t>(src) % vs == 0) {
    kernel(src, f32, precision_, n, dst, p, c);
  } else {
    // Misaligned input (e.g. a view into a message buffer): stage it through an aligned buffer.
    alignas(64) double stage[4096];
    const auto* bytes = static_cast<const std::uint8_t*>(src);
    const std::size_t per = sizeof(stage) / vs;
    for (std::size_t i = 0; i < n; i += per) {
      const std::size_t m = n - i < per ? n - i : per;
      std::memcpy(stage, bytes + i * vs, m * vs);
      kernel(stage, f32, precision_, m, dst + i * precision_, p, c);
    }
  }
  QuantizeStats s;
  s.values = n;
  s.nan = c.nan;
  s.below = c.below;
  s.above = c.above;
  return s;
}

QuantizeStats Quantizer::run_box(const void* src, ValueType type, const std::array<int, 3>& size,
                                 std::uint8_t* dst, std::size_t row_stride, std::size_t slice_stride) const {
  QuantizeStats total;
  if (size[0] <= 0 || size[1] <= 0 || size[2] <= 0) return total;
  const std::size_t nx = std::size_t(size[0]), ny = std::size_t(size[1]), rows = ny * std::size_t(size[2]);
  const std::size_t vs = value_size(type), row_bytes = nx * std::size_t(precision_);
  const auto* in = static_cast<const std::uint8_t*>(src);
  auto row_dst = [&](std::size_t r) { return dst + (r % ny) * row_stride + (r / ny) * slice_stride; };
  if (row_stride == row_bytes && slice_stride == row_bytes * ny) return run(src, type, nx * rows, dst);

  constexpr std::size_t kStage = 16384;  // bytes of codes per staged chunk
  if (row_bytes * 4 > kStage) {          // long rows: no staging needed
    for (std::size_t r = 0; r < rows; ++r) total += run(in + r * nx * vs, type, nx, row_dst(r));
    return total;
  }
  alignas(64) std::uint8_t stage[kStage];
  const std::size_t per = kStage / row_bytes;  // whole rows per chunk
  for (std::size_t r = 0; r < rows; r += per) {
    const std::size_t m = rows - r < per ? rows - r : per;
    total += run(in + r * nx * vs, type, m * nx, stage);
    for (std::size_t k = 0; k < m; ++k) std::memcpy(row_dst(r + k), stage + k * row_bytes, row_bytes);
  }
  return total;
}

const char* quantizer_isa() {
  return picked().isa;
}

}  // namespace povstream::scene
