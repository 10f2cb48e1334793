#include "povstream/mesh/marching_cubes.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <stdexcept>
#include <thread>

#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "case_table.hpp"
#include "povstream/mesh/slab.hpp"

namespace povstream::mesh {
namespace {

using detail::cube_cases;

// The volume seen through one layer of gas samples (index -1 and dims on each axis) when outside_is_gas.
// Only the planes held are in memory (all of them, for extract()); coordinates are the whole volume's.
template <class T>
class Field {
 public:
  Field(const SlabInput<T>& in, const ExtractOptions& o)
      : values_(in.values), n_(in.dims), z0_(in.held.begin), iso_(o.iso), gas_(gas_value(o.iso)) {
    sx_ = 1;
    sy_ = std::int64_t(n_[0]);
    sz_ = std::int64_t(n_[0]) * n_[1];
  }
  bool in_range(int x, int y, int z) const {
    return x >= 0 && y >= 0 && z >= 0 && x < n_[0] && y < n_[1] && z < n_[2];
  }
  std::int64_t index(int x, int y, int z) const { return x * sx_ + y * sy_ + (z - z0_) * sz_; }
  // The value used for interpolation: gas outside the volume and for NaN/Inf.
  double value(int x, int y, int z) const {
    if (!in_range(x, y, z)) return gas_;
    const double v = values_[index(x, y, z)];
    return std::isfinite(v) ? v : gas_;
  }
  // 3x3x3 Sobel (Youngs) gradient: central differences smoothed with (1, 2, 1) across.
  std::array<double, 3> gradient(int x, int y, int z) const {
    double s[3][3][3];  // s[c][b][a]: the value at (x + a - 1, y + b - 1, z + c - 1)
    if (x >= 1 && y >= 1 && z >= 1 && x + 1 < n_[0] && y + 1 < n_[1] && z + 1 < n_[2]) {
      const T* p = values_ + index(x - 1, y - 1, z - 1);
      for (int c = 0; c < 3; ++c)
        for (int b = 0; b < 3; ++b)
          for (int a = 0; a < 3; ++a) {
            const double v = p[c * sz_ + b * sy_ + a];
            s[c][b][a] = std::isfinite(v) ? v : gas_;
          }
    } else {
      for (int c = 0; c < 3; ++c)
        for (int b = 0; b < 3; ++b)
          for (int a = 0; a < 3; ++a) s[c][b][a] = value(x + a - 1, y + b - 1, z + c - 1);
    }
    std::array<double, 3> g{0, 0, 0};
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i) {
        const double w = (1 + (i == 1)) * (1 + (j == 1));
        g[0] += w * (s[j][i][2] - s[j][i][0]);
        g[1] += w * (s[j][2][i] - s[j][0][i]);
        g[2] += w * (s[2][j][i] - s[0][j][i]);
      }
    return g;
  }
  double iso() const { return iso_; }

 private:
  const T* values_;
  std::array<int, 3> n_;
  int z0_;  // the first plane held
  double iso_, gas_;
  std::int64_t sx_, sy_, sz_;
};

// How a vertex's own normal came out (normal_ok).
constexpr std::uint8_t kUnusable = 0, kOutward = 1, kInward = 2;

// Inside/outside of the volume as bit rows, one plane per padded z of planes [first, last] (-1 .. nz for
// the whole volume): row y + 1 (y = -1 .. ny) holds bit x + 1 for sample x (x = -1 .. nx); the padding bits
// and the gas planes are 0. Crossed edges and active cubes are found 64 samples at a time with shifts and
// XORs, and only they are visited.
class Bits {
 public:
  Bits(std::array<int, 3> dims, int first, int last)
      : words_((dims[0] + 2 + 1 + 63) / 64),
        rows_(dims[1] + 2),
        first_(first),
        bits_(std::size_t(std::max(0, last - first + 1)) * rows_ * words_, 0) {}
  int words() const { return words_; }
  const std::uint64_t* row(int y, int z) const {
    return bits_.data() + (std::size_t(z - first_) * rows_ + (y + 1)) * words_;
  }
  std::uint64_t* row(int y, int z) { return bits_.data() + (std::size_t(z - first_) * rows_ + (y + 1)) * words_; }

 private:
  int words_, rows_, first_;
  std::vector<std::uint64_t> bits_;
};

// Bits b + 1 .. b + 64 of a row as one word (b = 64 w): the right-hand neighbours of word w's bits.
inline std::uint64_t next_bits(const std::uint64_t* r, int w, int words) {
  return (r[w] >> 1) | (w + 1 < words ? r[w + 1] << 63 : 0);
}

inline int lowest_bit(std::uint64_t v) {
  return __builtin_ctzll(v);
}

// Sobel gradients of the samples of two planes, computed on first use (a sample is an endpoint of up
// to six crossed edges).
struct GradientCache {
  std::vector<std::array<float, 3>> g[2];
  std::vector<int> stamp[2];  // plane index + 2 of the value held (0: none)
};

// The output arrays are large and written once, front to back: on Linux they are asked for transparent
// huge pages, so that first touch faults once per 2 MiB instead of once per 4 KiB (page faults, not the
// meshing, otherwise dominate on virtual machines).
template <class V>
void huge_pages(V& v) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t kHuge = std::uintptr_t(2) << 20;
  const auto begin = reinterpret_cast<std::uintptr_t>(v.data());
  const auto end = begin + v.capacity() * sizeof(typename V::value_type);
  const auto first = (begin + kHuge - 1) & ~(kHuge - 1), last = end & ~(kHuge - 1);
  if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);  // advice only
#else
  (void)v;
#endif
}

// Runs f(0) .. f(n - 1) on n threads (n = 1: on this one); rethrows the first failure.
template <class F>
void parallel(int n, F&& f) {
  if (n == 1) return f(0);
  std::vector<std::thread> pool;
  std::vector<std::exception_ptr> errors(n);
  for (int c = 0; c < n; ++c)
    pool.emplace_back([&, c] {
      try {
        f(c);
      } catch (...) {
        errors[c] = std::current_exception();
      }
    });
  for (auto& t : pool) t.join();
  for (auto& e : errors)
    if (e) std::rethrow_exception(e);
}

// Meshes planes [z0, z1) of a volume (every plane, for extract()) from the samples the slab holds, its
// vertices numbered from a base. Threads split the slab into chunks of planes the same way processes split
// the volume into slabs: a chunk's last cubes use the next chunk's first plane's vertex numbers, which the
// counting pass gives before any vertex is made.
template <class T>
class Extractor {
 public:
  Extractor(const SlabInput<T>& in, const ExtractOptions& o, PlaneRange planes, int threads)
      : in_(in), opt_(o), f_(in, o), m_{} {
    const int pad = o.outside_is_gas ? 1 : 0;
    for (int i = 0; i < 3; ++i) lo_[i] = -pad, hi_[i] = in.dims[i] - 1 + pad;
    z0_ = planes.begin;
    z1_ = std::max(planes.begin, planes.end);
    bits_ = Bits(in.dims, z0_, z1_ > z0_ ? std::min(z1_ + 1, hi_[2]) : z0_ - 1);
    px_ = in.dims[0] + 2;
    py_ = in.dims[1] + 2;
    words_ = bits_.words();
    // Cubes and x-edges start at bits lo + 1 .. hi (their left sample).
    edge_valid_.assign(words_, 0);
    for (int b = lo_[0] + 1; b <= hi_[0]; ++b) edge_valid_[b / 64] |= std::uint64_t(1) << (b % 64);
    count(threads);
  }

  std::uint64_t vertex_count() const { return vertex_offset_.back(); }
  std::uint64_t non_finite_samples() const { return m_.non_finite_samples; }

  void make(std::uint64_t base) {
    base_ = base;
    const std::uint64_t nv = vertex_offset_.back();
    // A closed surface has F = 2 (V - chi) triangles: about 2 V, a little more where it has handles.
    const std::uint64_t nt = append_ ? 2 * nv + nv / 32 + 64 : triangle_offset_.back();
    if (nv == 0 || (!append_ && nt == 0)) return;
    if (base + nv >= (std::uint64_t(1) << 32)) throw std::length_error("mesh: more than 2^32 vertices");
    const bool normals = opt_.normals != NormalSource::None;
    m_.vertices.reserve(nv);
    m_.triangles.reserve(nt);
    if (normals) m_.normals.reserve(nv), ok_.reserve(nv);
    huge_pages(m_.vertices);
    huge_pages(m_.triangles);
    huge_pages(m_.normals);
    if (!append_) {
      m_.vertices.resize(nv);
      m_.triangles.resize(nt);
      if (normals) m_.normals.resize(nv), ok_.resize(nv);
    }
    const int n = int(first_.size()) - 1;
    parallel(n, [&](int c) { make_chunk(first_[c], first_[c + 1]); });
  }

  std::uint64_t triangle_count() const { return m_.triangles.size(); }
  std::uint64_t how_many(std::uint8_t ok) const { return std::uint64_t(std::count(ok_.begin(), ok_.end(), ok)); }

  void orient(bool flip) {
    if (!flip) return;
    for (std::size_t i = 0; i < ok_.size(); ++i)
      if (ok_[i] != kUnusable)
        for (float& c : m_.normals[i]) c = -c;
  }

  // The sums of the triangles' normals for the next slab's first plane, whose owner adds them to the
  // vertices there without a usable normal.
  NormalSums seam_sums() {
    if (opt_.normals == NormalSource::None || m_.vertices.empty()) return {};
    const auto& seam = seam_positions();
    NormalSums to_next(seam.size(), std::array<float, 3>{0, 0, 0});
    if (!seam.empty()) add_face_normals([&](std::uint64_t i) -> float* { return i < own() ? nullptr : to_next[i - own()].data(); });
    return to_next;
  }

  // Where a vertex's own normal is unusable (vanishing or inward gradient), the area-weighted average of
  // its triangles' normals. A slab's vertices may all lie in its last plane, their triangles in the
  // previous slab (an open volume's top): they still take that slab's sums.
  void fill_unusable(const NormalSums& from_previous) {
    if (opt_.normals == NormalSource::None || m_.vertices.empty()) return;
    if (std::find(ok_.begin(), ok_.end(), kUnusable) == ok_.end()) return;
    // The unusable normals are 0, or the previous slab's sums: add the face normals to them.
    for (std::size_t i = 0; i < from_previous.size() && i < own(); ++i)
      if (!ok_[i]) m_.normals[i] = from_previous[i];
    add_face_normals([&](std::uint64_t i) -> float* { return i < own() && !ok_[i] ? m_.normals[i].data() : nullptr; });
    for (std::size_t i = 0; i < own(); ++i) {
      if (ok_[i]) continue;
      auto& s = m_.normals[i];
      const double len = std::sqrt(double(s[0]) * s[0] + double(s[1]) * s[1] + double(s[2]) * s[2]);
      s = len > 0 ? std::array<float, 3>{float(s[0] / len), float(s[1] / len), float(s[2] / len)}
                  : std::array<float, 3>{0, 0, 1};
    }
  }

  Mesh take() { return std::move(m_); }

 private:
  std::size_t at(int x, int y) const { return std::size_t(y + 1) * px_ + std::size_t(x + 1); }
  std::uint64_t own() const { return m_.vertices.size(); }

  // The positions of the next slab's first plane's vertices (the same arithmetic as their owner's), which
  // the last cube layer's triangles use.
  const std::vector<std::array<double, 3>>& seam_positions() {
    if (!seam_ && z1_ <= hi_[2]) {
      seam_.emplace();
      for_plane_vertices(z1_, [&](std::uint32_t, int x, int y, int axis, std::size_t) {
        seam_->push_back(point(x, y, z1_, axis).p);
      });
    }
    if (!seam_) seam_.emplace();
    return *seam_;
  }

  // Adds every triangle's normal (its area's weight) to the sums sum(v) gives for its vertices (v: the
  // vertex's number from the slab's first; nullptr: none), in triangle order.
  template <class Sum>
  void add_face_normals(Sum&& sum) {
    const auto& seam = seam_positions();
    for (const auto& t : m_.triangles) {
      const std::uint64_t v[3] = {t[0] - base_, t[1] - base_, t[2] - base_};
      float* s[3] = {sum(v[0]), sum(v[1]), sum(v[2])};
      if (!s[0] && !s[1] && !s[2]) continue;
      auto at = [&](std::uint64_t i) -> const std::array<double, 3>& {
        return i < own() ? m_.vertices[i] : seam[i - own()];
      };
      const auto &a = at(v[0]), &b = at(v[1]), &c = at(v[2]);
      const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]},
                   w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
      const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
      for (float* p : s)
        if (p)
          for (int k = 0; k < 3; ++k) p[k] += float(n[k]);
    }
  }

  // 1: classify the samples the slab reads; 2: count each plane's vertices and each cube layer's
  // triangles. With these offsets make() puts everything in place (the order is the same for any number
  // of threads, and of slabs).
  void count(int threads) {
    const int planes = z1_ - z0_;
    threads = std::max(1, std::min(threads, planes / 2));
    first_.assign(threads + 1, z0_);
    for (int c = 0; c <= threads; ++c) first_[c] = z0_ + int(std::int64_t(planes) * c / threads);
    std::vector<std::uint64_t> non_finite(threads, 0);
    const int nz = in_.dims[2];
    if (planes > 0)
      parallel(threads, [&](int c) {
        std::vector<std::uint8_t> bytes(std::size_t(words_) * 64 + 8, 0);
        // The last chunk also classifies the two planes above the slab, which it reads but does not own.
        const int end = c + 1 == threads ? z1_ + 2 : first_[c + 1];
        for (int z = std::max(0, first_[c]); z < std::min(nz, end); ++z) {
          const std::uint64_t bad = classify(z, bytes);
          if (z < z1_) non_finite[c] += bad;
        }
      });
    for (auto n : non_finite) m_.non_finite_samples += n;
    // One thread appends in id order (the arrays' pages are touched once) and needs no triangle offsets;
    // several write in place.
    append_ = threads == 1;
    vertex_offset_.assign(planes + 1, 0);
    triangle_offset_.assign(planes + 1, 0);
    if (planes > 0)
      parallel(threads, [&](int c) {
        for (int z = first_[c]; z < first_[c + 1]; ++z) {
          vertex_offset_[z - z0_ + 1] = count_vertices(z);
          if (z < hi_[2] && !append_) triangle_offset_[z - z0_ + 1] = count_triangles(z);
        }
      });
    for (int i = 0; i < planes; ++i) {
      vertex_offset_[i + 1] += vertex_offset_[i];
      triangle_offset_[i + 1] += triangle_offset_[i];
    }
  }

  std::uint64_t classify(int z, std::vector<std::uint8_t>& bytes) {
    const int nx = in_.dims[0];
    const T* v = in_.values + std::int64_t(z - in_.held.begin) * nx * in_.dims[1];
    const T iso = static_cast<T>(opt_.iso);
    // A float threshold that rounds differently from the double one compares in double.
    const bool exact_iso = static_cast<double>(iso) == opt_.iso;
    std::uint64_t bad = 0;
    for (int y = 0; y < in_.dims[1]; ++y) {
      const T* vr = v + std::int64_t(y) * nx;
      std::uint8_t* out = bytes.data() + 1;  // byte x + 1 for sample x; byte 0 and the tail stay 0
      if (exact_iso) {
        for (int x = 0; x < nx; ++x) {
          const T s = vr[x];
          const bool finite = std::abs(s) <= std::numeric_limits<T>::max();
          bad += !finite;
          out[x] = finite & (s > iso);
        }
      } else {
        for (int x = 0; x < nx; ++x) {
          const T s = vr[x];
          const bool finite = std::abs(s) <= std::numeric_limits<T>::max();
          bad += !finite;
          out[x] = finite & (double(s) > opt_.iso);
        }
      }
      std::uint64_t* row = bits_.row(y, z);
      for (int w = 0; w < words_; ++w) {
        std::uint64_t word = 0;
        for (int k = 0; k < 8; ++k) {
          std::uint64_t chunk;
          std::memcpy(&chunk, bytes.data() + 64 * w + 8 * k, 8);
          // Eight 0/1 bytes -> eight bits (byte i -> bit i).
          word |= ((chunk * 0x0102040810204080ull) >> 56) << (8 * k);
        }
        row[w] = word;
      }
    }
    return bad;
  }

  // The crossed edges plane z owns (x- and y-edges in it, z-edges to plane z + 1) of row y, word w.
  struct Crossed {
    std::uint64_t x, y, z;
  };
  Crossed crossed(int y, int z, int w) const {
    const std::uint64_t* r = bits_.row(y, z);
    Crossed c;
    c.x = (r[w] ^ next_bits(r, w, words_)) & edge_valid_[w];
    c.y = y < hi_[1] ? r[w] ^ bits_.row(y + 1, z)[w] : 0;
    c.z = z < hi_[2] ? r[w] ^ bits_.row(y, z + 1)[w] : 0;
    return c;
  }

  std::uint64_t count_vertices(int z) const {
    std::uint64_t n = 0;
    for (int y = lo_[1]; y <= hi_[1]; ++y)
      for (int w = 0; w < words_; ++w) {
        const auto c = crossed(y, z, w);
        n += __builtin_popcountll(c.x) + __builtin_popcountll(c.y) + __builtin_popcountll(c.z);
      }
    return n;
  }

  // Calls f(x, y, case) for every active cube of layer z (between planes z and z + 1).
  template <class F>
  void cubes(int z, F&& f) const {
    for (int y = lo_[1]; y < hi_[1]; ++y) {
      const std::uint64_t *ra = bits_.row(y, z), *rb = bits_.row(y + 1, z), *rc = bits_.row(y, z + 1),
                          *rd = bits_.row(y + 1, z + 1);
      for (int w = 0; w < words_; ++w) {
        const std::uint64_t a = ra[w], b = rb[w], c = rc[w], d = rd[w];
        const std::uint64_t an = next_bits(ra, w, words_), bn = next_bits(rb, w, words_),
                            cn = next_bits(rc, w, words_), dn = next_bits(rd, w, words_);
        // A cube is active unless its 8 corners agree.
        std::uint64_t act =
            ((a ^ b) | (a ^ c) | (a ^ d) | (a ^ an) | (a ^ bn) | (a ^ cn) | (a ^ dn)) & edge_valid_[w];
        for (; act; act &= act - 1) {
          const int j = lowest_bit(act);
          const int k = int((a >> j) & 1) | int((an >> j) & 1) << 1 | int((b >> j) & 1) << 2 |
                        int((bn >> j) & 1) << 3 | int((c >> j) & 1) << 4 | int((cn >> j) & 1) << 5 |
                        int((d >> j) & 1) << 6 | int((dn >> j) & 1) << 7;
          f(64 * w + j - 1, y, k);
        }
      }
    }
  }

  std::uint64_t count_triangles(int z) const {
    const auto& cases = cube_cases();
    std::uint64_t n = 0;
    cubes(z, [&](int, int, int k) { n += cases[k].triangles; });
    return n;
  }

  // Planes z0 .. z1 - 1 make their vertices and cube layers z0 .. z1 - 1 their triangles.
  void make_chunk(int z0, int z1) {
    const std::size_t plane = std::size_t(px_) * py_;
    std::vector<std::uint32_t> ids[2][3];  // vertex ids of planes z and z + 1 (by z mod 2)
    for (auto& p : ids)
      for (auto& a : p) a.assign(plane, 0);
    GradientCache cache;
    if (opt_.normals == NormalSource::Gradient)
      for (int k = 0; k < 2; ++k) cache.g[k].resize(plane), cache.stamp[k].assign(plane, 0);
    const auto& cases = cube_cases();
    for (int p = z0; p <= z1 && p <= hi_[2]; ++p) {
      auto& id = ids[p & 1];
      // Plane z1 belongs to the next chunk (or slab): only its ids are needed here.
      plane_vertices(p, id, p < z1 ? &cache : nullptr);
      if (p == z0) continue;
      const int z = p - 1;
      const auto &i0 = ids[z & 1], &i1 = id;
      auto* tri = append_ ? nullptr : m_.triangles.data() + triangle_offset_[z - z0_];
      cubes(z, [&](int x, int y, int k) {
        const std::size_t i = at(x, y);
        const auto& cc = cases[k];
        std::uint32_t v[12];
        const std::uint16_t e = cc.edges;
        if (e & 0x001) v[0] = i0[0][i];
        if (e & 0x002) v[1] = i0[0][i + px_];
        if (e & 0x004) v[2] = i1[0][i];
        if (e & 0x008) v[3] = i1[0][i + px_];
        if (e & 0x010) v[4] = i0[1][i];
        if (e & 0x020) v[5] = i0[1][i + 1];
        if (e & 0x040) v[6] = i1[1][i];
        if (e & 0x080) v[7] = i1[1][i + 1];
        if (e & 0x100) v[8] = i0[2][i];
        if (e & 0x200) v[9] = i0[2][i + 1];
        if (e & 0x400) v[10] = i0[2][i + px_];
        if (e & 0x800) v[11] = i0[2][i + px_ + 1];
        for (int t = 0; t < cc.triangles; ++t) {
          const std::array<std::uint32_t, 3> tv{v[cc.edge[t][0]], v[cc.edge[t][1]], v[cc.edge[t][2]]};
          if (append_)
            m_.triangles.push_back(tv);
          else
            *tri++ = tv;
        }
      });
    }
  }

  // Calls f(id, x, y, axis, at(x, y)) for the crossed edges plane z owns, in the order of their ids: y,
  // x, then x-, y-, z-edge.
  template <class F>
  void for_plane_vertices(int z, F&& f) const {
    std::uint32_t next = std::uint32_t(base_ + vertex_offset_[z - z0_]);
    for (int y = lo_[1]; y <= hi_[1]; ++y)
      for (int w = 0; w < words_; ++w) {
        const auto c = crossed(y, z, w);
        for (std::uint64_t any = c.x | c.y | c.z; any; any &= any - 1) {
          const int j = lowest_bit(any);
          const std::uint64_t bit = std::uint64_t(1) << j;
          const int x = 64 * w + j - 1;
          const std::size_t i = at(x, y);
          for (int axis = 0; axis < 3; ++axis)
            if ((axis == 0 ? c.x : axis == 1 ? c.y : c.z) & bit) f(next++, x, y, axis, i);
        }
      }
  }

  // Gives the crossed edges plane z owns their ids and, with a cache (the plane is this chunk's), makes
  // their vertices.
  void plane_vertices(int z, std::vector<std::uint32_t> (&ids)[3], GradientCache* cache) {
    for_plane_vertices(z, [&](std::uint32_t id, int x, int y, int axis, std::size_t i) {
      if (cache) vertex(id, x, y, z, axis, *cache);
      ids[axis][i] = id;
    });
  }

  const std::array<float, 3>& gradient(int x, int y, int z, GradientCache& cache) const {
    const int slot = z & 1;
    const std::size_t i = at(x, y);
    auto& g = cache.g[slot][i];
    if (cache.stamp[slot][i] != z + 2) {
      cache.stamp[slot][i] = z + 2;
      const auto d = f_.gradient(x, y, z);
      g = {float(d[0]), float(d[1]), float(d[2])};
    }
    return g;
  }

  // Where the surface crosses the edge from sample (x, y, z) along `axis`.
  struct EdgePoint {
    std::array<double, 3> p;
    double t, va, vb;
  };
  EdgePoint point(int x, int y, int z, int axis) const {
    int b[3] = {x, y, z};
    b[axis] += 1;
    EdgePoint e;
    e.va = f_.value(x, y, z), e.vb = f_.value(b[0], b[1], b[2]);
    double t = (e.va - f_.iso()) / (e.va - e.vb);
    if (!(t >= kEdgeMargin)) t = kEdgeMargin;  // also NaN
    if (!(t <= 1 - kEdgeMargin)) t = 1 - kEdgeMargin;
    e.t = t;
    e.p = {double(x), double(y), double(z)};
    e.p[axis] += t;
    for (int k = 0; k < 3; ++k) e.p[k] += in_.first_cell[k] - 0.5;
    return e;
  }

  void vertex(std::uint32_t id, int x, int y, int z, int axis, GradientCache& cache) {
    int b[3] = {x, y, z};
    b[axis] += 1;
    const EdgePoint e = point(x, y, z, axis);
    const double t = e.t;
    if (append_)
      m_.vertices.push_back(e.p);
    else
      m_.vertices[id - base_] = e.p;
    if (opt_.normals == NormalSource::None) return;
    // The direction out of the liquid along this edge: a normal pointing against it is not trusted.
    const double exit = e.va > e.vb ? 1.0 : -1.0;
    std::array<double, 3> n{0, 0, 0};
    if (opt_.normals == NormalSource::Gradient) {
      const auto& ga = gradient(x, y, z, cache);
      const auto& gb = gradient(b[0], b[1], b[2], cache);
      for (int k = 0; k < 3; ++k) n[k] = -((1 - t) * ga[k] + t * gb[k]);
    } else {
      const bool ia = f_.in_range(x, y, z), ib = f_.in_range(b[0], b[1], b[2]);
      const float* na = ia ? in_.given_normals + 3 * f_.index(x, y, z) : nullptr;
      const float* nb = ib ? in_.given_normals + 3 * f_.index(b[0], b[1], b[2]) : nullptr;
      const double wa = na ? (nb ? 1 - t : 1.0) : 0.0, wb = nb ? (na ? t : 1.0) : 0.0;
      for (int k = 0; k < 3; ++k) n[k] = (na ? wa * na[k] : 0.0) + (nb ? wb * nb[k] : 0.0);
    }
    const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    // A gradient against the edge's way out of the liquid (a vanishing one across a one-cell sheet) is not
    // trusted. The solver's normals are, whichever way they point: kOutward/kInward record how they meet
    // the edge, and the majority decides the solver's convention for all of them (orient()).
    const bool usable = std::isfinite(len) && len > 1e-12;
    const bool along = n[axis] * exit > 0;
    const std::uint8_t ok = !usable                               ? kUnusable
                            : opt_.normals == NormalSource::Given ? (along ? kOutward : kInward)
                            : along                               ? kOutward
                                                                  : kUnusable;
    const auto unit = ok != kUnusable
                          ? std::array<float, 3>{float(n[0] / len), float(n[1] / len), float(n[2] / len)}
                          : std::array<float, 3>{0, 0, 0};
    if (append_) {
      m_.normals.push_back(unit);
      ok_.push_back(ok);
    } else {
      m_.normals[id - base_] = unit;
      ok_[id - base_] = ok;
    }
  }

  const SlabInput<T> in_;
  const ExtractOptions opt_;
  Field<T> f_;
  Bits bits_{{0, 0, 0}, 0, -1};
  Mesh m_;
  int lo_[3], hi_[3];
  int z0_ = 0, z1_ = 0;  // the slab's planes
  int px_, py_, words_;
  std::uint64_t base_ = 0;  // the number of the slab's first vertex
  std::vector<int> first_;  // the threads' chunks: planes first_[c] .. first_[c + 1] - 1
  std::vector<std::uint64_t> edge_valid_;
  std::vector<std::uint64_t> vertex_offset_, triangle_offset_;  // by plane / cube layer - z0_, prefix sums
  std::vector<std::uint8_t> ok_;  // how each vertex's own normal came out (kOutward, ...)
  std::optional<std::vector<std::array<double, 3>>> seam_;  // seam_positions(), once made
  bool append_ = false;
};

void validate_options(const ExtractOptions& o) {
  if (!std::isfinite(o.iso)) throw std::invalid_argument("mesh: iso must be finite");
  if (o.threads < 0) throw std::invalid_argument("mesh: threads must be >= 0");
}

void validate_dims(const std::array<int, 3>& dims) {
  for (int i = 0; i < 3; ++i)
    if (dims[i] <= 0)
      throw std::invalid_argument("mesh: dims must be positive, got " + std::to_string(dims[0]) + "," +
                                  std::to_string(dims[1]) + "," + std::to_string(dims[2]));
}

// The samples: present, and the normals when they are read.
void validate_samples(const void* values, const std::array<int, 3>& dims, const ExtractOptions& o) {
  if (!values) throw std::invalid_argument("mesh: no values");
  if (dims[0] > (1 << 28) || dims[1] > (1 << 28) || dims[2] > (1 << 28))
    throw std::invalid_argument("mesh: a dimension exceeds 2^28");
  if (o.normals == NormalSource::Given && !o.given_normals)
    throw std::invalid_argument("mesh: NormalSource::Given without given_normals");
}

template <class T>
void validate(const VolumeView<T>& v, const ExtractOptions& o) {
  if (!std::isfinite(o.iso)) throw std::invalid_argument("mesh: iso must be finite");
  validate_dims(v.dims);
  validate_samples(v.values, v.dims, o);
  validate_options(o);
}

int thread_count(const ExtractOptions& o) {
  return o.threads == 0 ? int(std::max(1u, std::thread::hardware_concurrency())) : o.threads;
}

}  // namespace

double gas_value(double iso) {
  return iso > 0 ? 0.0 : iso - 1;
}

PlaneRange slab_planes(int nz, bool outside_is_gas, int part, int parts) {
  const int pad = outside_is_gas ? 1 : 0;
  const std::int64_t planes = std::int64_t(nz) + 2 * pad;
  return {int(-pad + planes * part / parts), int(-pad + planes * (part + 1) / parts)};
}

PlaneRange slab_samples(PlaneRange planes, int nz, NormalSource normals) {
  if (planes.empty()) return {0, 0};
  const int below = normals == NormalSource::Gradient ? 1 : 0;
  PlaneRange r{std::max(0, planes.begin - below), std::min(nz, planes.end + 2)};
  return r.empty() ? PlaneRange{0, 0} : r;
}

template <class T>
struct SlabMesher<T>::Impl {
  Impl(const SlabInput<T>& in, const ExtractOptions& o, PlaneRange planes) : ex(in, o, planes, thread_count(o)) {}
  Extractor<T> ex;
};

template <class T>
SlabMesher<T>::SlabMesher(const SlabInput<T>& in, const ExtractOptions& options, PlaneRange planes) {
  ExtractOptions o = options;
  o.given_normals = in.given_normals;
  validate_options(o);
  validate_dims(in.dims);
  const PlaneRange all = slab_planes(in.dims[2], options.outside_is_gas, 0, 1);
  if (planes.begin < all.begin || planes.end > all.end)
    throw std::invalid_argument("mesh: the slab's planes " + std::to_string(planes.begin) + ".." +
                                std::to_string(planes.end) + " lie outside the volume's");
  const PlaneRange need = slab_samples(planes, in.dims[2], options.normals);
  if (!need.empty() && (in.held.begin > need.begin || in.held.end < need.end))
    throw std::invalid_argument("mesh: a slab of planes " + std::to_string(planes.begin) + ".." +
                                std::to_string(planes.end) + " reads samples " + std::to_string(need.begin) +
                                ".." + std::to_string(need.end) + ", more than those held");
  if (!need.empty()) validate_samples(in.values, in.dims, o);
  impl_ = std::make_unique<Impl>(in, o, planes);
}

template <class T>
SlabMesher<T>::~SlabMesher() = default;
template <class T>
std::uint64_t SlabMesher<T>::vertex_count() const {
  return impl_->ex.vertex_count();
}
template <class T>
std::uint64_t SlabMesher<T>::non_finite_samples() const {
  return impl_->ex.non_finite_samples();
}
template <class T>
void SlabMesher<T>::make(std::uint64_t vertex_base) {
  impl_->ex.make(vertex_base);
}
template <class T>
std::uint64_t SlabMesher<T>::triangle_count() const {
  return impl_->ex.triangle_count();
}
template <class T>
std::uint64_t SlabMesher<T>::outward() const {
  return impl_->ex.how_many(kOutward);
}
template <class T>
std::uint64_t SlabMesher<T>::inward() const {
  return impl_->ex.how_many(kInward);
}
template <class T>
std::uint64_t SlabMesher<T>::unusable() const {
  return impl_->ex.how_many(kUnusable);
}
template <class T>
void SlabMesher<T>::orient(bool flip) {
  impl_->ex.orient(flip);
}
template <class T>
NormalSums SlabMesher<T>::seam_sums() {
  return impl_->ex.seam_sums();
}
template <class T>
void SlabMesher<T>::fill_unusable_normals(const NormalSums& from_previous) {
  impl_->ex.fill_unusable(from_previous);
}
template <class T>
Mesh SlabMesher<T>::take() {
  return impl_->ex.take();
}

template class SlabMesher<float>;
template class SlabMesher<double>;

// The whole volume as one slab.
template <class T>
Mesh extract(const VolumeView<T>& volume, const ExtractOptions& options) {
  validate(volume, options);
  SlabInput<T> in;
  in.values = volume.values;
  in.given_normals = options.given_normals;
  in.dims = volume.dims;
  in.first_cell = volume.first_cell;
  in.held = {0, volume.dims[2]};
  SlabMesher<T> slab(in, options, slab_planes(volume.dims[2], options.outside_is_gas, 0, 1));
  slab.make(0);
  if (slab.triangle_count() == 0)
    return Mesh{{}, {}, {}, slab.non_finite_samples()};  // vertices without cubes (thin, open)
  if (options.normals != NormalSource::None) {
    // The solver's normals point into the liquid when most of them do (a count: deterministic).
    if (options.normals == NormalSource::Given) slab.orient(slab.inward() > slab.outward());
    slab.fill_unusable_normals({});
  }
  return slab.take();
}

template Mesh extract<float>(const VolumeView<float>&, const ExtractOptions&);
template Mesh extract<double>(const VolumeView<double>&, const ExtractOptions&);

}  // namespace povstream::mesh
