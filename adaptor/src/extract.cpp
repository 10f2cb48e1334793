#include "extract.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string_view>
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

namespace povstream::adaptor {
namespace detail {

// The rows of a box, row_bytes each: row (j, k) starts at src + j * sy + k * sz (byte strides).
struct RowBlock {
  const std::uint8_t* src;
  std::size_t row_bytes, ny, nz;
  std::ptrdiff_t sy, sz;
};

// The norm is the one computation per cell on the solver's thread. It is accumulated in double whatever
// the input type, and compiled for AVX-512, AVX2 and baseline x86-64, chosen at load time (the build
// itself stays portable): the wider vector units are much faster than SSE2. GCC dispatches the clones of
// functions with external linkage only, hence namespace detail rather than an anonymous one.
#define POVSTREAM_MULTIVERSION __attribute__((target_clones("avx512f", "avx2", "default")))

// |v| accumulated in double, stored as T: the one formula every layout's loop uses.
template <class T>
inline T norm3(double a, double b, double c) {
  return static_cast<T>(std::sqrt(a * a + b * b + c * c));
}

// Is a double norm outside the range where the plain formula is accurate (above 2^511, or nonzero below
// 2^-511: see fix_extreme_norms)? Branch-free, so that the loops below stay vectorized.
constexpr double kNormSafeHi = 0x1p511, kNormSafeLo = 0x1p-511;
inline int extreme(double r) {
  return (r > kNormSafeHi) | ((r < kNormSafeLo) & (r != 0.0));
}

// The row loops return whether a double row needs fix_extreme_norms (never for float: its squares fit).
template <class T>
inline bool norm_soa(const T* __restrict x, const T* __restrict y, const T* __restrict z, int n,
                     T* __restrict out) {
  int hits = 0;
  for (int i = 0; i < n; ++i) {
    out[i] = norm3<T>(x[i], y[i], z[i]);
    if constexpr (sizeof(T) == 8) hits |= extreme(out[i]);
  }
  return hits != 0;
}

template <class T>
inline bool norm_aos(const T* __restrict v, int n, T* __restrict out) {
  int hits = 0;
  for (int i = 0; i < n; ++i) {
    out[i] = norm3<T>(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
    if constexpr (sizeof(T) == 8) hits |= extreme(out[i]);
  }
  return hits != 0;
}

POVSTREAM_MULTIVERSION bool norm_row_soa(const double* x, const double* y, const double* z, int n,
                                         double* out) {
  return norm_soa(x, y, z, n, out);
}
POVSTREAM_MULTIVERSION bool norm_row_soa(const float* x, const float* y, const float* z, int n, float* out) {
  return norm_soa(x, y, z, n, out);
}
POVSTREAM_MULTIVERSION bool norm_row_aos(const double* v, int n, double* out) {
  return norm_aos(v, n, out);
}
POVSTREAM_MULTIVERSION bool norm_row_aos(const float* v, int n, float* out) {
  return norm_aos(v, n, out);
}

#if defined(__x86_64__) && defined(__GNUC__)
// Streaming copy: plain stores up to the destination's first vector boundary and after its last one,
// non-temporal stores in between. The widest stores the CPU has are the fastest (wider ones drain the
// write-combining buffers faster), chosen once at load time.
// The source is prefetched into L2 this far ahead: after a time step the solver's block comes from memory,
// and the hardware prefetchers alone leave the copy short of bandwidth (bench_solver_frame measures it).
// Prefetches past the end are harmless.
constexpr std::size_t kPrefetchAhead = 2048;
inline void prefetch_ahead(const std::uint8_t* p) {
  _mm_prefetch(reinterpret_cast<const char*>(p + kPrefetchAhead), _MM_HINT_T1);
}

template <std::size_t W>
inline std::size_t head_bytes(const std::uint8_t* dst, std::size_t bytes) {
  return std::min(bytes, (W - reinterpret_cast<std::uintptr_t>(dst) % W) % W);
}

__attribute__((target("avx512f"))) inline void stream_copy_avx512(std::uint8_t* dst, const std::uint8_t* src,
                                                                  std::size_t bytes) {
  std::size_t o = head_bytes<64>(dst, bytes);
  if (o) std::memcpy(dst, src, o);
  for (; o + 64 <= bytes; o += 64) {
    prefetch_ahead(src + o);
    _mm512_stream_si512(reinterpret_cast<__m512i*>(dst + o), _mm512_loadu_si512(src + o));
  }
  if (o < bytes) std::memcpy(dst + o, src + o, bytes - o);
}

__attribute__((target("avx"))) inline void stream_copy_avx(std::uint8_t* dst, const std::uint8_t* src,
                                                           std::size_t bytes) {
  std::size_t o = head_bytes<32>(dst, bytes);
  if (o) std::memcpy(dst, src, o);
  for (; o + 32 <= bytes; o += 32) {
    if (o % 64 == 0) prefetch_ahead(src + o);
    _mm256_stream_si256(reinterpret_cast<__m256i*>(dst + o),
                        _mm256_loadu_si256(reinterpret_cast<const __m256i*>(src + o)));
  }
  if (o < bytes) std::memcpy(dst + o, src + o, bytes - o);
}

inline void stream_copy_sse2(std::uint8_t* dst, const std::uint8_t* src, std::size_t bytes) {
  std::size_t o = head_bytes<16>(dst, bytes);
  if (o) std::memcpy(dst, src, o);
  for (; o + 16 <= bytes; o += 16) {
    if (o % 64 == 0) prefetch_ahead(src + o);
    _mm_stream_si128(reinterpret_cast<__m128i*>(dst + o),
                     _mm_loadu_si128(reinterpret_cast<const __m128i*>(src + o)));
  }
  if (o < bytes) std::memcpy(dst + o, src + o, bytes - o);
}

void plain_copy(std::uint8_t* dst, const std::uint8_t* src, std::size_t bytes) {
  std::memcpy(dst, src, bytes);
}

// The rows of a box in one call, so that the per-row work is the copy itself (no indirect call per row:
// a 64^3 float block has 4096 rows of 256 bytes).
template <void (*Copy)(std::uint8_t*, const std::uint8_t*, std::size_t)>
inline __attribute__((always_inline)) void rows_with(std::uint8_t* dst, const RowBlock& b) {
  for (std::size_t k = 0; k < b.nz; ++k)
    for (std::size_t j = 0; j < b.ny; ++j, dst += b.row_bytes)
      Copy(dst, b.src + j * b.sy + k * b.sz, b.row_bytes);
}
__attribute__((target("avx512f"))) void stream_rows_avx512(std::uint8_t* dst, const RowBlock& b) {
  rows_with<stream_copy_avx512>(dst, b);
}
__attribute__((target("avx"))) void stream_rows_avx(std::uint8_t* dst, const RowBlock& b) {
  rows_with<stream_copy_avx>(dst, b);
}
void stream_rows_sse2(std::uint8_t* dst, const RowBlock& b) {
  rows_with<stream_copy_sse2>(dst, b);
}
void plain_rows(std::uint8_t* dst, const RowBlock& b) {
  rows_with<plain_copy>(dst, b);
}

// POVSTREAM_ADAPTOR_STORES=plain selects ordinary stores instead, for benchmarks (docs/BENCHMARKS.md).
using StreamRows = void (*)(std::uint8_t*, const RowBlock&);
const StreamRows stream_rows = [] {
  if (const char* e = std::getenv("POVSTREAM_ADAPTOR_STORES"); e && std::string_view(e) == "plain")
    return &plain_rows;
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f")) return &stream_rows_avx512;
  if (__builtin_cpu_supports("avx")) return &stream_rows_avx;
  return &stream_rows_sse2;
}();
using StreamCopy = void (*)(std::uint8_t*, const std::uint8_t*, std::size_t);
const StreamCopy stream_copy = [] {
  if (const char* e = std::getenv("POVSTREAM_ADAPTOR_STORES"); e && std::string_view(e) == "plain")
    return &plain_copy;
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f")) return &stream_copy_avx512;
  if (__builtin_cpu_supports("avx")) return &stream_copy_avx;
  return &stream_copy_sse2;
}();
#endif

}  // namespace detail

namespace {

using detail::norm_row_aos;
using detail::norm_row_soa;

// Offset (in elements) of global cell (i, j, k) from the allocation's first element.
struct Addressing {
  std::int64_t ox, oy, oz, sx, sy, sz, sc;
  explicit Addressing(const povstream_patch& p)
      : ox(p.lo[0] - p.ghost),
        oy(p.lo[1] - p.ghost),
        oz(p.lo[2] - p.ghost),
        sx(p.stride_x),
        sy(p.stride_y),
        sz(p.stride_z),
        sc(p.stride_c) {}
  std::int64_t at(int i, int j, int k) const { return (i - ox) * sx + (j - oy) * sy + (k - oz) * sz; }
};

// Where extracted values go. The send buffer was last read by the network thread on another CPU, so
// ordinary stores into it first have to take every cache line back from that CPU, which costs several
// times a memcpy into a buffer of our own. Patches are therefore written with non-temporal (streaming)
// stores, which need no line ownership; small patches gain as well. Rows of existing values are streamed
// straight from the solver's memory, a whole box per call (detail::stream_rows); computed rows (norms)
// are produced into a row-sized buffer that stays in L1 first. (Staging several rows and streaming them in
// one go is slower: the staging loads keep aliasing the pending streaming stores modulo 4 KiB.)
class Output {
 public:
  static constexpr std::size_t kRowBytes = 4096;  // computed values at a time

  explicit Output(void* out) : out_(static_cast<std::uint8_t*>(out)) {}
  Output(const Output&) = delete;
  Output& operator=(const Output&) = delete;
  ~Output() {
#if defined(__x86_64__) && defined(__GNUC__)
    if (kStream) _mm_sfence();  // streaming stores are weakly ordered: complete before the hand-over
#endif
  }

  // Copies the rows of b (existing values), one after the other.
  void copy_rows(const detail::RowBlock& b) {
#if defined(__x86_64__) && defined(__GNUC__)
    detail::stream_rows(out_, b);
#else
    std::uint8_t* d = out_;
    for (std::size_t k = 0; k < b.nz; ++k)
      for (std::size_t j = 0; j < b.ny; ++j, d += b.row_bytes)
        std::memcpy(d, b.src + j * b.sy + k * b.sz, b.row_bytes);
#endif
    out_ += b.row_bytes * b.ny * b.nz;
  }
  // Space for up to kRowBytes of computed values, then commit(bytes written).
  template <class T>
  T* row() {
    return reinterpret_cast<T*>(kStream ? row_ : out_);
  }
  void commit(std::size_t bytes) {
    if (kStream) stream(row_, bytes);
    out_ += bytes;
  }

 private:
#if defined(__x86_64__) && defined(__GNUC__)
  static constexpr bool kStream = true;
  void stream(const std::uint8_t* src, std::size_t bytes) {
    detail::stream_copy(out_, src, bytes);
  }
#else
  static constexpr bool kStream = false;  // other architectures: plain stores
  void stream(const std::uint8_t* src, std::size_t bytes) {
    std::memcpy(out_, src, bytes);
  }
#endif

  std::uint8_t* out_;
  alignas(64) std::uint8_t row_[kRowBytes];
};

// Calls f(pointer to the first cell, n) for every row of the box in output order, in pieces of at most
// `piece` cells.
template <class T, class RowFn>
void for_each_row(const T* base, const Addressing& a, const config::CellBox& b, int piece, RowFn f) {
  const int nx = b.hi[0] - b.lo[0] + 1;
  for (int k = b.lo[2]; k <= b.hi[2]; ++k)
    for (int j = b.lo[1]; j <= b.hi[1]; ++j)
      for (int i0 = 0; i0 < nx; i0 += piece) f(base + a.at(b.lo[0] + i0, j, k), std::min(piece, nx - i0));
}

// Rows of values computed by f(first cell, n, destination).
template <class T, class RowFn>
void computed_rows(const T* base, const Addressing& a, const config::CellBox& b, Output& out, RowFn f) {
  for_each_row(base, a, b, static_cast<int>(Output::kRowBytes / sizeof(T)), [&](const T* first, int n) {
    f(first, n, out.row<T>());
    out.commit(sizeof(T) * n);
  });
}

template <class T>
void extract_scalar(const T* base, const Addressing& a, const config::CellBox& b, Output& out) {
  if (a.sx == 1) {
    detail::RowBlock rows;
    rows.src = reinterpret_cast<const std::uint8_t*>(base + a.at(b.lo[0], b.lo[1], b.lo[2]));
    rows.row_bytes = sizeof(T) * std::size_t(b.hi[0] - b.lo[0] + 1);
    rows.ny = std::size_t(b.hi[1] - b.lo[1] + 1);
    rows.nz = std::size_t(b.hi[2] - b.lo[2] + 1);
    rows.sy = std::ptrdiff_t(sizeof(T)) * a.sy;
    rows.sz = std::ptrdiff_t(sizeof(T)) * a.sz;
    out.copy_rows(rows);
    return;
  }
  computed_rows(base, a, b, out, [sx = a.sx](const T* first, int n, T* __restrict dst) {
    for (int i = 0; i < n; ++i) dst[i] = first[i * sx];
  });
}

// The norm squares its components. In double that overflows to +Inf for |v| above ~2^512 (1.3e154) and
// loses digits below ~2^-511 (1.5e-154), where the squares are subnormal. Such results are recomputed
// with the components scaled by a power of two (exact), i.e. with the plain formula's accuracy at any
// magnitude. The check (detail::extreme) is fused into the row loops; the fix-up runs only for rows that
// have such cells, and only on those cells.
// Not caught: a vector whose every component is below ~2^-537 (2.3e-162): its squares flush to 0 and its
// norm reads 0, like a true zero vector's (an absolute error below 2.3e-162). Float input never gets near
// either end (its squares fit a double with room to spare). Non-finite components keep the plain
// formula's result (+Inf, or NaN), as for float input.
double scaled_norm(double a, double b, double c) {
  const double m = std::max({std::fabs(a), std::fabs(b), std::fabs(c)});
  if (!std::isfinite(a) || !std::isfinite(b) || !std::isfinite(c) || m == 0.0)
    return detail::norm3<double>(a, b, c);
  const int e = std::ilogb(m);
  a = std::scalbn(a, -e), b = std::scalbn(b, -e), c = std::scalbn(c, -e);
  return std::scalbn(std::sqrt(a * a + b * b + c * c), e);
}

// Recomputes the extreme cells of a row of n double norms; v(i) -> cell i's first component, the others
// sc apart.
template <class CellAt>
void fix_extreme_norms(CellAt v, std::int64_t sc, int n, double* dst) {
  for (int i = 0; i < n; ++i)
    if (detail::extreme(dst[i])) {
      const double* c = v(i);
      dst[i] = scaled_norm(c[0], c[sc], c[2 * sc]);
    }
}
template <class CellAt>
void fix_extreme_norms(CellAt, std::int64_t, int, float*) {}

template <class T>
void extract_norm(const T* base, const Addressing& a, const config::CellBox& b, Output& out) {
  if (a.sx == 1)  // one plane per component
    computed_rows(base, a, b, out, [sc = a.sc](const T* row, int n, T* dst) {
      if (norm_row_soa(row, row + sc, row + 2 * sc, n, dst))
        fix_extreme_norms([row](int i) { return row + i; }, sc, n, dst);
    });
  else if (a.sx == 3 && a.sc == 1)  // interleaved xyz
    computed_rows(base, a, b, out, [](const T* row, int n, T* dst) {
      if (norm_row_aos(row, n, dst)) fix_extreme_norms([row](int i) { return row + 3 * i; }, 1, n, dst);
    });
  else
    computed_rows(base, a, b, out, [sx = a.sx, sc = a.sc](const T* row, int n, T* __restrict dst) {
      int hits = 0;
      for (int i = 0; i < n; ++i) {
        const T* v = row + i * sx;
        dst[i] = detail::norm3<T>(v[0], v[sc], v[2 * sc]);
        if constexpr (sizeof(T) == 8) hits |= detail::extreme(dst[i]);
      }
      if (hits) fix_extreme_norms([row, sx](int i) { return row + i * sx; }, sc, n, dst);
    });
}

template <class T>
void extract_typed(const povstream_patch& p, const config::CellBox& box, T* out) {
  const Addressing a(p);
  const T* base = static_cast<const T*>(p.data);
  Output sink(out);
  if (p.components == 1)
    extract_scalar(base, a, box, sink);
  else
    extract_norm(base, a, box, sink);
}

}  // namespace

std::size_t value_size(povstream_value_type t) {
  return t == POVSTREAM_FLOAT64 ? 8 : 4;
}

void stream_to_send_buffer(void* dst, const void* src, std::size_t bytes) {
#if defined(__x86_64__) && defined(__GNUC__)
  detail::stream_copy(static_cast<std::uint8_t*>(dst), static_cast<const std::uint8_t*>(src), bytes);
#else
  std::memcpy(dst, src, bytes);
#endif
}

void stream_fence() {
#if defined(__x86_64__) && defined(__GNUC__)
  _mm_sfence();
#endif
}

void extract(const povstream_patch& patch, const config::CellBox& box, void* out) {
  if (patch.type == POVSTREAM_FLOAT64)
    extract_typed(patch, box, static_cast<double*>(out));
  else
    extract_typed(patch, box, static_cast<float*>(out));
}

}  // namespace povstream::adaptor
