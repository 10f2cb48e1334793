#include "extract.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>

namespace povstream::adaptor {
namespace detail {

// The norm is the one computation per cell on the solver's thread. It is accumulated in double whatever
// the input type, and compiled for AVX-512, AVX2 and baseline x86-64, chosen at load time (the build
// itself stays portable): the vector units make it 2-3x faster than SSE2. GCC dispatches the clones of
// functions with external linkage only, hence namespace detail rather than an anonymous one.
#define POVSTREAM_MULTIVERSION __attribute__((target_clones("avx512f", "avx2", "default")))

// |v| accumulated in double, stored as T: the one formula every layout's loop uses.
template <class T>
inline T norm3(double a, double b, double c) {
  return static_cast<T>(std::sqrt(a * a + b * b + c * c));
}

template <class T>
inline void norm_soa(const T* __restrict x, const T* __restrict y, const T* __restrict z, int n,
                     T* __restrict out) {
  for (int i = 0; i < n; ++i) {
    out[i] = norm3<T>(x[i], y[i], z[i]);
  }
}

template <class T>
inline void norm_aos(const T* __restrict v, int n, T* __restrict out) {
  for (int i = 0; i < n; ++i) {
    out[i] = norm3<T>(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
  }
}

POVSTREAM_MULTIVERSION void norm_soa_f64(const double* x, const double* y, const double* z, int n,
                                         double* out) {
  norm_soa(x, y, z, n, out);
}
POVSTREAM_MULTIVERSION void norm_soa_f32(const float* x, const float* y, const float* z, int n, float* out) {
  norm_soa(x, y, z, n, out);
}
POVSTREAM_MULTIVERSION void norm_aos_f64(const double* v, int n, double* out) {
  norm_aos(v, n, out);
}
POVSTREAM_MULTIVERSION void norm_aos_f32(const float* v, int n, float* out) {
  norm_aos(v, n, out);
}

}  // namespace detail

namespace {

using detail::norm_aos_f32;
using detail::norm_aos_f64;
using detail::norm_soa_f32;
using detail::norm_soa_f64;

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

template <class T>
void extract_scalar(const T* base, const Addressing& a, const config::CellBox& b, T* out) {
  const int nx = b.hi[0] - b.lo[0] + 1;
  for (int k = b.lo[2]; k <= b.hi[2]; ++k)
    for (int j = b.lo[1]; j <= b.hi[1]; ++j) {
      const T* row = base + a.at(b.lo[0], j, k);
      if (a.sx == 1) {
        std::memcpy(out, row, sizeof(T) * nx);
      } else {
        for (int i = 0; i < nx; ++i) out[i] = row[i * a.sx];
      }
      out += nx;
    }
}

inline void norm_row_soa(const double* x, const double* y, const double* z, int n, double* out) {
  norm_soa_f64(x, y, z, n, out);
}
inline void norm_row_soa(const float* x, const float* y, const float* z, int n, float* out) {
  norm_soa_f32(x, y, z, n, out);
}
inline void norm_row_aos(const double* v, int n, double* out) {
  norm_aos_f64(v, n, out);
}
inline void norm_row_aos(const float* v, int n, float* out) {
  norm_aos_f32(v, n, out);
}

template <class T>
void norm_row_strided(const T* row, std::int64_t sx, std::int64_t sc, int n, T* __restrict out) {
  for (int i = 0; i < n; ++i) {
    const T* v = row + i * sx;
    out[i] = detail::norm3<T>(v[0], v[sc], v[2 * sc]);
  }
}

template <class T>
void extract_norm(const T* base, const Addressing& a, const config::CellBox& b, T* out) {
  const int nx = b.hi[0] - b.lo[0] + 1;
  for (int k = b.lo[2]; k <= b.hi[2]; ++k)
    for (int j = b.lo[1]; j <= b.hi[1]; ++j) {
      const T* row = base + a.at(b.lo[0], j, k);
      if (a.sx == 1)
        norm_row_soa(row, row + a.sc, row + 2 * a.sc, nx, out);  // one plane per component
      else if (a.sx == 3 && a.sc == 1)
        norm_row_aos(row, nx, out);  // interleaved xyz
      else
        norm_row_strided(row, a.sx, a.sc, nx, out);
      out += nx;
    }
}

template <class T>
void extract_typed(const povstream_patch& p, const config::CellBox& box, T* out) {
  const Addressing a(p);
  const T* base = static_cast<const T*>(p.data);
  if (p.components == 1)
    extract_scalar(base, a, box, out);
  else
    extract_norm(base, a, box, out);
}

}  // namespace

std::size_t value_size(povstream_value_type t) {
  return t == POVSTREAM_FLOAT64 ? 8 : 4;
}

void extract(const povstream_patch& patch, const config::CellBox& box, void* out) {
  if (patch.type == POVSTREAM_FLOAT64)
    extract_typed(patch, box, static_cast<double*>(out));
  else
    extract_typed(patch, box, static_cast<float*>(out));
}

}  // namespace povstream::adaptor
