#include "povstream/mesh/marching_cubes.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <thread>

#include "case_table.hpp"

namespace povstream::mesh {
namespace {

using detail::cube_cases;

constexpr std::uint32_t kTag = 0x80000000u;  // a vertex of the next chunk's first plane (local index below)

// The volume seen through one layer of gas samples (index -1 and dims on each axis) when outside_is_gas.
template <class T>
class Field {
 public:
  Field(const VolumeView<T>& v, const ExtractOptions& o)
      : values_(v.values), n_(v.dims), iso_(o.iso), gas_(gas_value(o.iso)) {
    sx_ = 1;
    sy_ = std::int64_t(n_[0]);
    sz_ = std::int64_t(n_[0]) * n_[1];
  }
  bool in_range(int x, int y, int z) const {
    return x >= 0 && y >= 0 && z >= 0 && x < n_[0] && y < n_[1] && z < n_[2];
  }
  std::int64_t index(int x, int y, int z) const { return x * sx_ + y * sy_ + z * sz_; }
  // The value used for interpolation: gas outside the volume and for NaN/Inf.
  double value(int x, int y, int z) const {
    if (!in_range(x, y, z)) return gas_;
    const double v = values_[index(x, y, z)];
    return std::isfinite(v) ? v : gas_;
  }
  bool inside(int x, int y, int z) const {
    if (!in_range(x, y, z)) return false;
    const double v = values_[index(x, y, z)];
    return v > iso_ && v <= std::numeric_limits<double>::max();
  }
  // 3x3x3 Sobel (Youngs) gradient: central differences smoothed with (1, 2, 1) across.
  std::array<double, 3> gradient(int x, int y, int z) const {
    std::array<double, 3> g{0, 0, 0};
    for (int b = -1; b <= 1; ++b)
      for (int a = -1; a <= 1; ++a) {
        const double w = (2 - std::abs(a)) * (2 - std::abs(b));
        g[0] += w * (value(x + 1, y + a, z + b) - value(x - 1, y + a, z + b));
        g[1] += w * (value(x + a, y + 1, z + b) - value(x + a, y - 1, z + b));
        g[2] += w * (value(x + a, y + b, z + 1) - value(x + a, y + b, z - 1));
      }
    return g;
  }
  const std::array<int, 3>& dims() const { return n_; }
  double iso() const { return iso_; }

 private:
  const T* values_;
  std::array<int, 3> n_;
  double iso_, gas_;
  std::int64_t sx_, sy_, sz_;
};

struct Chunk {
  std::vector<std::array<double, 3>> vertices;
  std::vector<std::array<float, 3>> normals;
  std::vector<std::uint8_t> normal_ok;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  std::uint64_t non_finite = 0;
};

template <class T>
class Extractor {
 public:
  Extractor(const VolumeView<T>& v, const ExtractOptions& o) : view_(v), opt_(o), f_(v, o) {
    const int pad = o.outside_is_gas ? 1 : 0;
    for (int i = 0; i < 3; ++i) lo_[i] = -pad, hi_[i] = v.dims[i] - 1 + pad;
    px_ = v.dims[0] + 2;
    py_ = v.dims[1] + 2;
  }

  // Planes z0 .. z1-1 (padded indices) own their vertices; slabs z0 .. z1-1 are meshed.
  void run(int z0, int z1, Chunk& out) {
    const std::size_t plane = std::size_t(px_) * py_;
    // Classes of planes p - 1, p, p + 1 (by p mod 3); vertex ids of planes p - 1 and p (by p mod 2).
    std::vector<std::uint8_t> cls[3];
    for (auto& c : cls) c.assign(plane, 0);
    std::vector<std::uint32_t> ids[2][3];
    for (auto& p : ids)
      for (auto& a : p) a.assign(plane, 0);
    classify(z0, cls[0], &out.non_finite);
    std::uint32_t counter = 0;
    for (int p = z0; p <= z1 && p <= hi_[2]; ++p) {
      const int c = (p - z0) % 3, cn = (p - z0 + 1) % 3, cp = (p - z0 + 2) % 3;
      const int d = (p - z0) & 1;
      const bool own = p < z1;  // plane z1 belongs to the next chunk: only its ids are needed
      const bool has_next = p + 1 <= hi_[2];
      if (has_next) classify(p + 1, cls[cn], p + 1 < z1 ? &out.non_finite : nullptr);
      if (!own) counter = 0;
      plane_vertices(p, cls[c], has_next ? &cls[cn] : nullptr, ids[d], counter, own ? &out : nullptr);
      if (p > z0) slab(cls[cp], cls[c], ids[d ^ 1], ids[d], out);
    }
  }

 private:
  std::size_t at(int x, int y) const { return std::size_t(y + 1) * px_ + std::size_t(x + 1); }

  void classify(int z, std::vector<std::uint8_t>& cls, std::uint64_t* non_finite) const {
    std::fill(cls.begin(), cls.end(), 0);
    if (z < 0 || z >= view_.dims[2]) return;
    const T* v = view_.values + std::int64_t(z) * view_.dims[0] * view_.dims[1];
    const T iso = static_cast<T>(opt_.iso);
    const bool exact_iso = static_cast<double>(iso) == opt_.iso;
    std::uint64_t bad = 0;
    for (int y = 0; y < view_.dims[1]; ++y) {
      std::uint8_t* row = &cls[at(0, y)];
      const T* vr = v + std::int64_t(y) * view_.dims[0];
      for (int x = 0; x < view_.dims[0]; ++x) {
        const T s = vr[x];
        const bool finite = std::abs(s) <= std::numeric_limits<T>::max();
        bad += !finite;
        row[x] = finite && (exact_iso ? s > iso : double(s) > opt_.iso);
      }
    }
    if (non_finite) *non_finite += bad;
  }

  // Assigns ids (own: chunk-local and creates the vertex; else: tagged plane-local) to the crossed edges
  // that plane z owns: x- and y-edges in it, z-edges to plane z + 1; in the order y, x, then x, y, z.
  void plane_vertices(int z, const std::vector<std::uint8_t>& c0, const std::vector<std::uint8_t>* c1,
                      std::vector<std::uint32_t> (&ids)[3], std::uint32_t& counter, Chunk* out) {
    for (int y = lo_[1]; y <= hi_[1]; ++y)
      for (int x = lo_[0]; x <= hi_[0]; ++x) {
        const std::size_t i = at(x, y);
        const bool a = c0[i];
        if (x < hi_[0] && a != c0[i + 1]) ids[0][i] = make(x, y, z, 0, counter, out);
        if (y < hi_[1] && a != c0[i + px_]) ids[1][i] = make(x, y, z, 1, counter, out);
        if (c1 && a != (*c1)[i]) ids[2][i] = make(x, y, z, 2, counter, out);
      }
  }

  std::uint32_t make(int x, int y, int z, int axis, std::uint32_t& counter, Chunk* out) {
    const std::uint32_t id = counter++;
    if (counter >= kTag) throw std::length_error("mesh: more than 2^31 vertices");
    if (!out) return id | kTag;
    int b[3] = {x, y, z};
    b[axis] += 1;
    const double va = f_.value(x, y, z), vb = f_.value(b[0], b[1], b[2]);
    double t = (va - f_.iso()) / (va - vb);
    if (!(t >= kEdgeMargin)) t = kEdgeMargin;  // also NaN
    if (!(t <= 1 - kEdgeMargin)) t = 1 - kEdgeMargin;
    std::array<double, 3> p{double(x), double(y), double(z)};
    p[axis] += t;
    for (int k = 0; k < 3; ++k) p[k] += view_.first_cell[k] - 0.5;
    out->vertices.push_back(p);
    if (opt_.normals == NormalSource::None) return id;
    // The direction out of the liquid along this edge: a normal pointing against it is not trusted.
    const double exit = f_.inside(x, y, z) ? 1.0 : -1.0;
    std::array<double, 3> n{0, 0, 0};
    if (opt_.normals == NormalSource::Gradient) {
      const auto ga = f_.gradient(x, y, z), gb = f_.gradient(b[0], b[1], b[2]);
      for (int k = 0; k < 3; ++k) n[k] = -((1 - t) * ga[k] + t * gb[k]);
    } else {
      const bool ia = f_.in_range(x, y, z), ib = f_.in_range(b[0], b[1], b[2]);
      const float* na = ia ? opt_.given_normals + 3 * f_.index(x, y, z) : nullptr;
      const float* nb = ib ? opt_.given_normals + 3 * f_.index(b[0], b[1], b[2]) : nullptr;
      const double wa = na ? (nb ? 1 - t : 1.0) : 0.0, wb = nb ? (na ? t : 1.0) : 0.0;
      for (int k = 0; k < 3; ++k) n[k] = (na ? wa * na[k] : 0.0) + (nb ? wb * nb[k] : 0.0);
      // The solver's convention may point either way: orient each out of the liquid along its edge.
      if (n[axis] * exit < 0)
        for (double& c : n) c = -c;
    }
    const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    const bool ok = std::isfinite(len) && len > 1e-12 && n[axis] * exit > 0;
    out->normals.push_back(ok ? std::array<float, 3>{float(n[0] / len), float(n[1] / len), float(n[2] / len)}
                              : std::array<float, 3>{0, 0, 0});
    out->normal_ok.push_back(ok);
    return id;
  }

  void slab(const std::vector<std::uint8_t>& c0, const std::vector<std::uint8_t>& c1,
            const std::vector<std::uint32_t> (&i0)[3], const std::vector<std::uint32_t> (&i1)[3],
            Chunk& out) {
    const auto& cases = cube_cases();
    for (int y = lo_[1]; y < hi_[1]; ++y)
      for (int x = lo_[0]; x < hi_[0]; ++x) {
        const std::size_t i = at(x, y);
        const int k = c0[i] | c0[i + 1] << 1 | c0[i + px_] << 2 | c0[i + px_ + 1] << 3 | c1[i] << 4 |
                      c1[i + 1] << 5 | c1[i + px_] << 6 | c1[i + px_ + 1] << 7;
        if (k == 0 || k == 255) continue;
        std::uint32_t v[12];
        v[0] = i0[0][i];
        v[1] = i0[0][i + px_];
        v[2] = i1[0][i];
        v[3] = i1[0][i + px_];
        v[4] = i0[1][i];
        v[5] = i0[1][i + 1];
        v[6] = i1[1][i];
        v[7] = i1[1][i + 1];
        v[8] = i0[2][i];
        v[9] = i0[2][i + 1];
        v[10] = i0[2][i + px_];
        v[11] = i0[2][i + px_ + 1];
        const auto& cc = cases[k];
        for (int t = 0; t < cc.triangles; ++t)
          out.triangles.push_back({v[cc.edge[t][0]], v[cc.edge[t][1]], v[cc.edge[t][2]]});
      }
  }

  const VolumeView<T>& view_;
  const ExtractOptions& opt_;
  Field<T> f_;
  int lo_[3], hi_[3];
  int px_, py_;
};

template <class T>
void validate(const VolumeView<T>& v, const ExtractOptions& o) {
  if (!std::isfinite(o.iso)) throw std::invalid_argument("mesh: iso must be finite");
  for (int i = 0; i < 3; ++i)
    if (v.dims[i] <= 0)
      throw std::invalid_argument("mesh: dims must be positive, got " + std::to_string(v.dims[0]) + "," +
                                  std::to_string(v.dims[1]) + "," + std::to_string(v.dims[2]));
  if (!v.values) throw std::invalid_argument("mesh: no values");
  if (v.dims[0] > (1 << 28) || v.dims[1] > (1 << 28) || v.dims[2] > (1 << 28))
    throw std::invalid_argument("mesh: a dimension exceeds 2^28");
  if (o.normals == NormalSource::Given && !o.given_normals)
    throw std::invalid_argument("mesh: NormalSource::Given without given_normals");
  if (o.threads < 0) throw std::invalid_argument("mesh: threads must be >= 0");
}

// Where a vertex's own normal is unusable (vanishing or inward gradient), the area-weighted average of
// its triangles' normals.
void fallback_normals(Mesh& m, const std::vector<std::uint8_t>& ok) {
  if (std::all_of(ok.begin(), ok.end(), [](std::uint8_t b) { return b != 0; })) return;
  std::vector<std::array<double, 3>> sum(m.vertices.size(), {0, 0, 0});
  for (const auto& t : m.triangles) {
    if (ok[t[0]] && ok[t[1]] && ok[t[2]]) continue;
    const auto &a = m.vertices[t[0]], &b = m.vertices[t[1]], &c = m.vertices[t[2]];
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]},
                 w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    for (const auto v : t)
      if (!ok[v])
        for (int k = 0; k < 3; ++k) sum[v][k] += n[k];
  }
  for (std::size_t v = 0; v < ok.size(); ++v) {
    if (ok[v]) continue;
    const auto& s = sum[v];
    const double len = std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    m.normals[v] = len > 0 ? std::array<float, 3>{float(s[0] / len), float(s[1] / len), float(s[2] / len)}
                           : std::array<float, 3>{0, 0, 1};
  }
}

}  // namespace

double gas_value(double iso) {
  return iso > 0 ? 0.0 : iso - 1;
}

template <class T>
Mesh extract(const VolumeView<T>& volume, const ExtractOptions& options) {
  validate(volume, options);
  Extractor<T> ex(volume, options);
  const int pad = options.outside_is_gas ? 1 : 0;
  const int z_lo = -pad, z_end = volume.dims[2] + pad;  // planes z_lo .. z_end - 1
  const int planes = z_end - z_lo;
  int threads =
      options.threads == 0 ? int(std::max(1u, std::thread::hardware_concurrency())) : options.threads;
  threads = std::max(1, std::min(threads, planes / 2));
  std::vector<Chunk> chunks(threads);
  std::vector<int> first(threads + 1);
  for (int c = 0; c <= threads; ++c) first[c] = z_lo + int(std::int64_t(planes) * c / threads);
  if (threads == 1) {
    ex.run(first[0], first[1], chunks[0]);
  } else {
    std::vector<std::thread> pool;
    std::vector<std::exception_ptr> errors(threads);
    for (int c = 0; c < threads; ++c)
      pool.emplace_back([&, c] {
        try {
          ex.run(first[c], first[c + 1], chunks[c]);
        } catch (...) {
          errors[c] = std::current_exception();
        }
      });
    for (auto& t : pool) t.join();
    for (auto& e : errors)
      if (e) std::rethrow_exception(e);
  }
  Mesh m;
  std::vector<std::uint8_t> ok;
  std::size_t nv = 0, nt = 0;
  for (const auto& c : chunks) nv += c.vertices.size(), nt += c.triangles.size();
  if (nv >= kTag) throw std::length_error("mesh: more than 2^31 vertices");
  m.vertices.reserve(nv);
  m.triangles.reserve(nt);
  std::uint32_t offset = 0;
  for (std::size_t c = 0; c < chunks.size(); ++c) {
    auto& ch = chunks[c];
    const std::uint32_t next = offset + std::uint32_t(ch.vertices.size());
    for (auto t : ch.triangles) {
      for (auto& v : t) v = (v & kTag) ? next + (v & ~kTag) : offset + v;
      m.triangles.push_back(t);
    }
    m.vertices.insert(m.vertices.end(), ch.vertices.begin(), ch.vertices.end());
    m.normals.insert(m.normals.end(), ch.normals.begin(), ch.normals.end());
    ok.insert(ok.end(), ch.normal_ok.begin(), ch.normal_ok.end());
    m.non_finite_samples += ch.non_finite;
    offset = next;
    std::vector<std::array<double, 3>>().swap(ch.vertices);
  }
  if (m.triangles.empty()) {
    m.vertices.clear();
    m.normals.clear();
  } else if (options.normals != NormalSource::None) {
    fallback_normals(m, ok);
  }
  return m;
}

template Mesh extract<float>(const VolumeView<float>&, const ExtractOptions&);
template Mesh extract<double>(const VolumeView<double>&, const ExtractOptions&);

}  // namespace povstream::mesh
