#include "surface.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "povstream/wire/cell_mask.hpp"

namespace povstream::adaptor {
namespace {

// Bits of a cell in the padded side map: which sides its neighbourhood holds.
constexpr std::uint8_t kLiquid = 1, kGas = 2;

template <class T>
const T* cell_ptr(const povstream_patch& p, int x, int y, int z) {
  return static_cast<const T*>(p.data) + (x - p.lo[0] + p.ghost) * p.stride_x +
         std::ptrdiff_t(y - p.lo[1] + p.ghost) * p.stride_y +
         std::ptrdiff_t(z - p.lo[2] + p.ghost) * p.stride_z;
}

// The bits of T's 1 and 0: a value is its side's default when its bits are (-0.0 is not 0.0 to the mesh).
template <class T>
struct Bits;
template <>
struct Bits<float> {
  using U = std::uint32_t;
};
template <>
struct Bits<double> {
  using U = std::uint64_t;
};

// out = OR over [-r, r] along `axis` of in, over a box of dims n (cells beyond the box ignored).
void dilate_axis(const std::uint8_t* in, std::uint8_t* out, const std::array<int, 3>& n, int axis, int r) {
  const std::ptrdiff_t step = axis == 0 ? 1 : axis == 1 ? n[0] : std::ptrdiff_t(n[0]) * n[1];
  const int len = n[axis];
  for (int z = 0; z < n[2]; ++z)
    for (int y = 0; y < n[1]; ++y) {
      const std::ptrdiff_t row = (std::ptrdiff_t(z) * n[1] + y) * n[0];
      const std::uint8_t* a = in + row;
      std::uint8_t* o = out + row;
      if (axis == 0) {
        for (int i = 0; i < len; ++i) {
          if (i >= r && i + r < len) break;
          std::uint8_t v = 0;
          for (int d = -r; d <= r; ++d)
            if (i + d >= 0 && i + d < len) v |= a[i + d];
          o[i] = v;
        }
        if (r == 1)
          for (int i = 1; i + 1 < len; ++i) o[i] = a[i - 1] | a[i] | a[i + 1];
        else
          for (int i = 2; i + 2 < len; ++i) o[i] = a[i - 2] | a[i - 1] | a[i] | a[i + 1] | a[i + 2];
        for (int i = std::max(r, len - r); i < len; ++i) {
          std::uint8_t v = 0;
          for (int d = -r; d <= r; ++d)
            if (i + d >= 0 && i + d < len) v |= a[i + d];
          o[i] = v;
        }
      } else {
        const int c = axis == 1 ? y : z;
        std::memcpy(o, a, std::size_t(n[0]));
        for (int d = -r; d <= r; ++d) {
          if (d == 0 || c + d < 0 || c + d >= len) continue;
          const std::uint8_t* b = a + d * step;
          for (int i = 0; i < n[0]; ++i) o[i] |= b[i];
        }
      }
    }
}

// A box dilation of radius r from `in` into `out` (via `tmp`).
void dilate(const std::vector<std::uint8_t>& in, std::vector<std::uint8_t>& out,
            std::vector<std::uint8_t>& tmp, const std::array<int, 3>& n, int r) {
  tmp.resize(in.size());
  out.resize(in.size());
  dilate_axis(in.data(), tmp.data(), n, 0, r);
  dilate_axis(tmp.data(), out.data(), n, 1, r);
  dilate_axis(out.data(), tmp.data(), n, 2, r);
  out.swap(tmp);
}

template <class T>
void classify_typed(const povstream_patch& p, const config::CellBox& b, const std::array<int, 3>& domain,
                    double iso, bool normals, SurfaceBand& out) {
  using U = typename Bits<T>::U;
  const auto s = b.size();
  const std::size_t n = static_cast<std::size_t>(b.cells());
  constexpr int R = kValueReach;
  const std::array<int, 3> pn{s[0] + 2 * R, s[1] + 2 * R, s[2] + 2 * R};
  const std::size_t pcells = std::size_t(pn[0]) * pn[1] * pn[2];
  out.liquid.resize(n);
  out.band.resize(n);
  out.sides.resize(pcells);
  // The padding: cells of other ranks are unknown (both sides), beyond the domain gas. Row by row: a
  // padded row lies beyond the domain (y or z outside) or holds, left and right of the block, R cells
  // each beyond the block (other ranks' or beyond the domain).
  auto outside = [&](int a, int g) { return g < 1 || g > domain[a]; };
  for (int z = 0; z < pn[2]; ++z)
    for (int y = 0; y < pn[1]; ++y) {
      std::uint8_t* row = out.sides.data() + (std::size_t(z) * pn[1] + y) * pn[0];
      const int gy = b.lo[1] - R + y, gz = b.lo[2] - R + z;
      if (outside(1, gy) || outside(2, gz)) {
        std::memset(row, kGas, std::size_t(pn[0]));
        continue;
      }
      const bool in_block = gy >= b.lo[1] && gy <= b.hi[1] && gz >= b.lo[2] && gz <= b.hi[2];
      for (int x = 0; x < pn[0]; ++x) {
        if (in_block && x == R) x += s[0];  // the block's own cells are filled below
        if (x >= pn[0]) break;
        row[x] = outside(0, b.lo[0] - R + x) ? kGas : (kLiquid | kGas);
      }
    }
  // One pass over the block's values: side and default-ness (kept in band[] until the band is known:
  // 2 always travels, 1 travels if the mesher may read it, 0 never).
  const U one = [] {
    const T v = 1;
    U u;
    std::memcpy(&u, &v, sizeof u);
    return u;
  }();
  std::uint64_t non_finite = 0;
  std::size_t i = 0;
  for (int z = b.lo[2]; z <= b.hi[2]; ++z)
    for (int y = b.lo[1]; y <= b.hi[1]; ++y) {
      const T* src = cell_ptr<T>(p, b.lo[0], y, z);
      std::uint8_t* side =
          out.sides.data() + (std::size_t(z - b.lo[2] + R) * pn[1] + (y - b.lo[1] + R)) * pn[0] + R;
      std::uint8_t* liq = out.liquid.data() + i;
      std::uint8_t* band = out.band.data() + i;
      const std::ptrdiff_t sx = p.stride_x;
      for (int x = 0; x < s[0]; ++x) {
        const T v = src[std::ptrdiff_t(x) * sx];
        U u;
        std::memcpy(&u, &v, sizeof u);
        // As the mesher decides (compared in double; NaN and +-Inf are gas).
        const bool liquid = (double(v) > iso) & (v <= std::numeric_limits<T>::max());
        const bool finite = std::isfinite(v);
        const bool dflt = u == (liquid ? one : U(0));
        liq[x] = liquid;
        side[x] = liquid ? kLiquid : kGas;
        band[x] = !finite ? 2 : dflt ? 0 : 1;
        non_finite += !finite;
      }
      i += std::size_t(s[0]);
    }
  out.non_finite = non_finite;

  auto mixed_of = [&](std::vector<std::uint8_t>& dst, std::size_t& count, bool values) {
    count = 0;
    std::size_t k = 0;
    for (int z = 0; z < s[2]; ++z)
      for (int y = 0; y < s[1]; ++y) {
        const std::uint8_t* d = out.dilated.data() + (std::size_t(z + R) * pn[1] + (y + R)) * pn[0] + R;
        std::uint8_t* o = dst.data() + k;
        std::size_t c = 0;
        if (values) {
          for (int x = 0; x < s[0]; ++x) {
            const std::uint8_t m = (o[x] >> 1) | (o[x] & (d[x] == (kLiquid | kGas)));
            o[x] = m;
            c += m;
          }
        } else {
          for (int x = 0; x < s[0]; ++x) {
            const std::uint8_t m = d[x] == (kLiquid | kGas);
            o[x] = m;
            c += m;
          }
        }
        count += c;
        k += std::size_t(s[0]);
      }
  };
  if (normals) {
    dilate(out.sides, out.dilated, out.tmp, pn, 1);  // 3x3x3
    out.normal_band.resize(n);
    mixed_of(out.normal_band, out.normal_cells, false);
    dilate(out.dilated, out.dilated2, out.tmp, pn, 1);  // 5x5x5
    out.dilated.swap(out.dilated2);
  } else {
    out.normal_band.clear();
    out.normal_cells = 0;
    dilate(out.sides, out.dilated, out.tmp, pn, 2);  // 5x5x5
  }
  mixed_of(out.band, out.band_cells, true);
}

template <class T>
void gather_typed(const povstream_patch& p, const config::CellBox& b, const std::uint8_t* band, T* out) {
  std::size_t i = 0;
  for (int z = b.lo[2]; z <= b.hi[2]; ++z)
    for (int y = b.lo[1]; y <= b.hi[1]; ++y) {
      const T* src = cell_ptr<T>(p, b.lo[0], y, z);
      for (int x = b.lo[0]; x <= b.hi[0]; ++x, ++i)
        if (band[i]) *out++ = src[std::ptrdiff_t(x - b.lo[0]) * p.stride_x];
    }
}

template <class T>
void gather_normals_typed(const povstream_patch& p, const config::CellBox& b, const std::uint8_t* marked,
                          float* out) {
  std::size_t i = 0;
  for (int z = b.lo[2]; z <= b.hi[2]; ++z)
    for (int y = b.lo[1]; y <= b.hi[1]; ++y) {
      const T* src = cell_ptr<T>(p, b.lo[0], y, z);
      for (int x = b.lo[0]; x <= b.hi[0]; ++x, ++i)
        if (marked[i]) {
          const T* c = src + std::ptrdiff_t(x - b.lo[0]) * p.stride_x;
          for (int k = 0; k < 3; ++k) *out++ = static_cast<float>(c[k * p.stride_c]);
        }
    }
}

}  // namespace

void classify_band(const povstream_patch& fill, const config::CellBox& block,
                   const std::array<int, 3>& domain, double iso, bool normals, SurfaceBand& out) {
  if (fill.type == POVSTREAM_FLOAT32)
    classify_typed<float>(fill, block, domain, iso, normals, out);
  else
    classify_typed<double>(fill, block, domain, iso, normals, out);
}

void gather_band_values(const povstream_patch& fill, const config::CellBox& block,
                        const std::vector<std::uint8_t>& band, void* out) {
  if (fill.type == POVSTREAM_FLOAT32)
    gather_typed(fill, block, band.data(), static_cast<float*>(out));
  else
    gather_typed(fill, block, band.data(), static_cast<double*>(out));
}

void gather_band_normals(const povstream_patch& normals, const config::CellBox& block,
                         const std::vector<std::uint8_t>& marked, float* out) {
  if (normals.type == POVSTREAM_FLOAT32)
    gather_normals_typed<float>(normals, block, marked.data(), out);
  else
    gather_normals_typed<double>(normals, block, marked.data(), out);
}

SurfaceProducer::SurfaceProducer(const std::optional<config::FreeSurfaceSpec>& spec,
                                 const std::array<int, 3>& domain)
    : spec_(spec), domain_(domain) {}

bool SurfaceProducer::send_mask(const std::vector<std::uint8_t>& mask, wire::SurfacePart part,
                                std::uint32_t patch, const config::CellBox& block, Frames& frames) {
  const wire::Encoding e = wire::encode_cell_mask(mask.data(), mask.size(), encoded_);
  Bulk bytes = frames.reserve(encoded_.size());
  if (!bytes.data()) return false;
  std::memcpy(bytes.data(), encoded_.data(), encoded_.size());
  PayloadSpec spec;
  spec.kind = wire::PAYLOAD_KIND_SURFACE;
  spec.sub = part;
  spec.patch = patch;
  spec.type = wire::VALUE_TYPE_UINT8;
  spec.box = &block;
  spec.encoding = e;
  spec.mask.digest = wire::cell_mask_digest(e, encoded_.data(), encoded_.size());
  frames.send(spec, std::move(bytes));
  return true;
}

void SurfaceProducer::put(const povstream_patch& fill, const povstream_patch* normals,
                          const config::CellBox& block, Frames& frames) {
  if (counted_frame_ != frames.number()) {
    counted_frame_ = frames.number();
    patches_ = 0;
  }
  const std::uint32_t patch = patches_++;
  if (frames.dropped()) return;
  classify_band(fill, block, domain_, spec_->iso(), normals != nullptr, band_);

  if (!send_mask(band_.liquid, wire::SURFACE_PART_LIQUID, patch, block, frames)) return;
  if (!send_mask(band_.band, wire::SURFACE_PART_BAND, patch, block, frames)) return;
  const bool f32 = fill.type == POVSTREAM_FLOAT32;
  Bulk values = frames.reserve(band_.band_cells * (f32 ? 4 : 8));
  if (!values.data()) return;
  gather_band_values(fill, block, band_.band, values.data());
  PayloadSpec spec;
  spec.kind = wire::PAYLOAD_KIND_SURFACE;
  spec.sub = wire::SURFACE_PART_VALUES;
  spec.patch = patch;
  spec.type = f32 ? wire::VALUE_TYPE_FLOAT32 : wire::VALUE_TYPE_FLOAT64;
  spec.records = band_.band_cells;
  frames.send(spec, std::move(values));
  if (!normals) return;

  if (!send_mask(band_.normal_band, wire::SURFACE_PART_NORMAL_BAND, patch, block, frames)) return;
  Bulk n = frames.reserve(band_.normal_cells * 3 * sizeof(float));
  if (!n.data()) return;
  gather_band_normals(*normals, block, band_.normal_band, reinterpret_cast<float*>(n.data()));
  spec.sub = wire::SURFACE_PART_NORMALS;
  spec.type = wire::VALUE_TYPE_FLOAT32;
  spec.components = 3;
  spec.records = band_.normal_cells;
  frames.send(spec, std::move(n));
}

}  // namespace povstream::adaptor
