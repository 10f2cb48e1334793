#include "povstream/mesh/simplify.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace povstream::mesh {
namespace {

using Vec = std::array<double, 3>;
using Tri = std::array<std::uint32_t, 3>;

inline Vec operator-(const Vec& a, const Vec& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
inline Vec operator+(const Vec& a, const Vec& b) {
  return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
}
inline Vec operator*(const Vec& a, double s) {
  return {a[0] * s, a[1] * s, a[2] * s};
}
inline double dot(const Vec& a, const Vec& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
inline Vec cross(const Vec& a, const Vec& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double norm2(const Vec& a) {
  return dot(a, a);
}

double dist2_point_segment(const Vec& p, const Vec& a, const Vec& b) {
  const Vec ab = b - a;
  const double l = norm2(ab);
  const double t = l > 0 ? std::clamp(dot(p - a, ab) / l, 0.0, 1.0) : 0.0;
  return norm2(p - (a + ab * t));
}

// Squared distance from p to triangle abc: the closest point by Voronoi regions (Ericson, Real-Time
// Collision Detection 5.1.5). A degenerate triangle falls back to its edges.
double dist2_point_triangle(const Vec& p, const Vec& a, const Vec& b, const Vec& c) {
  const Vec ab = b - a, ac = c - a, ap = p - a;
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return norm2(ap);
  const Vec bp = p - b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return norm2(bp);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0 && d1 - d3 > 0) return norm2(p - (a + ab * (d1 / (d1 - d3))));
  const Vec cp = p - c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return norm2(cp);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0 && d2 - d6 > 0) return norm2(p - (a + ac * (d2 / (d2 - d6))));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0 && (d4 - d3) + (d5 - d6) > 0)
    return norm2(p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)))));
  const double sum = va + vb + vc;
  if (!(sum > 0))
    return std::min({dist2_point_segment(p, a, b), dist2_point_segment(p, b, c), dist2_point_segment(p, c, a)});
  return norm2(p - (a + ab * (vb / sum) + ac * (vc / sum)));
}

// The input's triangles bucketed by the grid cells their bounding boxes touch (an open-addressing table of
// the occupied cells): the distance from a point to the input surface, searched only within a radius.
class TriangleGrid {
 public:
  TriangleGrid(const std::vector<Vec>& v, const std::vector<Tri>& t, double cell) : v_(v), t_(t), h_(cell) {
    sphere_.resize(t.size());
    for (std::size_t i = 0; i < t.size(); ++i) {
      const Vec c = (v[t[i][0]] + v[t[i][1]] + v[t[i][2]]) * (1.0 / 3);
      const double r2 = std::max({norm2(v[t[i][0]] - c), norm2(v[t[i][1]] - c), norm2(v[t[i][2]] - c)});
      sphere_[i] = {float(c[0]), float(c[1]), float(c[2]), float(std::sqrt(r2) * (1 + 1e-5) + 1e-5)};
    }
    std::size_t cap = 1024;
    while (cap < 2 * t.size()) cap <<= 1;
    resize(cap);
    for (int pass = 0; pass < 2; ++pass) {
      if (pass == 1) {
        std::uint32_t start = 0;
        for (auto& s : slots_)
          if (s.key != kEmpty) {
            s.start = start;
            start += s.count;
            s.count = 0;
          }
        items_.resize(start);
      }
      for (std::uint32_t i = 0; i < t.size(); ++i) {
        const auto [lo, hi] = box(i);
        for (int z = lo[2]; z <= hi[2]; ++z)
          for (int y = lo[1]; y <= hi[1]; ++y)
            for (int x = lo[0]; x <= hi[0]; ++x) {
              if (pass == 0) {
                ++insert(key(x, y, z)).count;
              } else {
                Slot& s = *find(key(x, y, z));
                items_[s.start + s.count++] = i;
              }
            }
      }
    }
  }

  // The distance from p to the nearest input triangle when one is within `limit`, else infinity; stops at
  // the first one within `enough` (then the distance returned is within enough, not necessarily the least).
  double distance(const Vec& p, double limit, double enough) const {
    const double e2 = enough * enough;
    double best = limit * limit;
    bool found = false;
    for_each_near(p, limit, [&](std::uint32_t i) {
      const Tri& t = t_[i];
      const double d2 = dist2_point_triangle(p, v_[t[0]], v_[t[1]], v_[t[2]]);
      if (d2 > best) return false;
      best = d2;
      found = true;
      return d2 <= e2;
    });
    return found ? std::sqrt(best) : std::numeric_limits<double>::infinity();
  }

  // A piece of a new triangle (corners q, centroid m) against the input triangles near it. Distance to one
  // triangle is convex: when one input triangle is within `bound` of all three corners, it is within
  // `bound` of every point of the piece (covered). Else the least distance from m (infinity beyond bound).
  struct PieceTest {
    bool covered = false;
    double centroid = std::numeric_limits<double>::infinity();
  };
  PieceTest piece(const Vec q[3], const Vec& m, double bound) const {
    PieceTest r;
    const double b2 = bound * bound;
    double best = std::numeric_limits<double>::infinity();
    for_each_near(m, bound, [&](std::uint32_t i) {
      // The triangle's bounding sphere (float, widened) rejects most candidates cheaply.
      const auto& sp = sphere_[i];
      const double dx = m[0] - sp[0], dy = m[1] - sp[1], dz = m[2] - sp[2], reach = bound + sp[3];
      if (dx * dx + dy * dy + dz * dz > reach * reach) return false;
      const Tri& t = t_[i];
      const Vec &a = v_[t[0]], &b = v_[t[1]], &c = v_[t[2]];
      const double d2 = dist2_point_triangle(m, a, b, c);
      if (d2 > b2) return false;
      best = std::min(best, d2);
      r.covered = dist2_point_triangle(q[0], a, b, c) <= b2 && dist2_point_triangle(q[1], a, b, c) <= b2 &&
                  dist2_point_triangle(q[2], a, b, c) <= b2;
      return r.covered;
    });
    r.centroid = std::sqrt(best);
    return r;
  }

 private:
  // Calls f(triangle index) for the triangles filed in the grid cells within r of p (a triangle that
  // spans several cells may come more than once), until f returns true.
  template <class F>
  void for_each_near(const Vec& p, double r, F f) const {
    const std::array<int, 3> lo{cell(p[0] - r), cell(p[1] - r), cell(p[2] - r)},
        hi{cell(p[0] + r), cell(p[1] + r), cell(p[2] + r)};
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y)
        for (int x = lo[0]; x <= hi[0]; ++x) {
          const Slot* s = find(key(x, y, z));
          if (!s) continue;
          for (std::uint32_t k = 0; k < s->count; ++k)
            if (f(items_[s->start + k])) return;
        }
  }

  static constexpr std::uint64_t kEmpty = ~std::uint64_t(0);
  struct Slot {
    std::uint64_t key = kEmpty;
    std::uint32_t start = 0, count = 0;
  };
  int cell(double x) const { return int(std::floor(x / h_)); }
  static std::uint64_t key(int x, int y, int z) {
    // 21 bits per axis, offset so that negative cells (the gas layer) stay distinct.
    return (std::uint64_t(std::uint32_t(x + (1 << 20)) & 0x1fffff) << 42) |
           (std::uint64_t(std::uint32_t(y + (1 << 20)) & 0x1fffff) << 21) |
           (std::uint64_t(std::uint32_t(z + (1 << 20)) & 0x1fffff));
  }
  static std::size_t hash(std::uint64_t k) {
    k ^= k >> 33;
    k *= 0xff51afd7ed558ccdULL;
    k ^= k >> 33;
    return std::size_t(k);
  }
  std::pair<std::array<int, 3>, std::array<int, 3>> box(std::uint32_t i) const {
    std::array<int, 3> lo, hi;
    for (int k = 0; k < 3; ++k) {
      const double a = v_[t_[i][0]][k], b = v_[t_[i][1]][k], c = v_[t_[i][2]][k];
      lo[k] = cell(std::min({a, b, c}));
      hi[k] = cell(std::max({a, b, c}));
    }
    return {lo, hi};
  }
  void resize(std::size_t cap) {
    std::vector<Slot> old;
    old.swap(slots_);
    slots_.assign(cap, Slot{});
    mask_ = cap - 1;
    used_ = 0;
    for (const Slot& s : old)
      if (s.key != kEmpty) insert(s.key).count = s.count;
  }
  Slot& insert(std::uint64_t k) {
    if (2 * (used_ + 1) > slots_.size()) resize(slots_.size() * 2);
    for (std::size_t i = hash(k) & mask_;; i = (i + 1) & mask_) {
      if (slots_[i].key == k) return slots_[i];
      if (slots_[i].key == kEmpty) {
        slots_[i].key = k;
        ++used_;
        return slots_[i];
      }
    }
  }
  const Slot* find(std::uint64_t k) const {
    for (std::size_t i = hash(k) & mask_;; i = (i + 1) & mask_) {
      if (slots_[i].key == k) return &slots_[i];
      if (slots_[i].key == kEmpty) return nullptr;
    }
  }
  Slot* find(std::uint64_t k) { return const_cast<Slot*>(std::as_const(*this).find(k)); }

  const std::vector<Vec>& v_;
  const std::vector<Tri>& t_;
  double h_;
  std::vector<Slot> slots_;
  std::size_t mask_ = 0, used_ = 0;
  std::vector<std::uint32_t> items_;
  std::vector<std::array<float, 4>> sphere_;  // centre and radius of each triangle
};

// A plane quadric: the symmetric 4x4 [A b; b^T c] as its 10 coefficients.
using Quadric = std::array<double, 10>;

double quadric_cost(const Quadric& q, const Vec& p) {
  const double x = p[0], y = p[1], z = p[2];
  return q[0] * x * x + 2 * q[1] * x * y + 2 * q[2] * x * z + 2 * q[3] * x + q[4] * y * y + 2 * q[5] * y * z +
         2 * q[6] * y + q[7] * z * z + 2 * q[8] * z + q[9];
}

struct HeapEntry {
  float cost;
  std::uint32_t vertex, version;
  bool operator<(const HeapEntry& o) const {  // std::priority_queue pops the largest: invert
    return cost != o.cost ? cost > o.cost : vertex > o.vertex;
  }
};

class Simplifier {
 public:
  Simplifier(const Mesh& in, const SimplifyOptions& o, SimplifyStats& stats)
      : in_(in),
        d_(o.max_distance),
        budget_(o.max_checks_per_triangle),
        cos_normal_(std::cos(o.max_normal_angle * M_PI / 180)),
        stats_(stats),
        pos_(in.vertices),
        nrm_(in.normals),
        tri_(in.triangles),
        grid_(in.vertices, in.triangles, grid_cell(in, o.max_distance)) {
    const std::size_t nv = pos_.size(), nt = tri_.size();
    tri_alive_.assign(nt, 1);
    vtri_.resize(nv);
    for (std::uint32_t f = 0; f < nt; ++f)
      for (std::uint32_t v : tri_[f]) vtri_[v].push_back(f);
    check_closed_manifold();
    quadric_.assign(nv, Quadric{});
    for (std::uint32_t f = 0; f < nt; ++f) {
      const Vec &a = pos_[tri_[f][0]], &b = pos_[tri_[f][1]], &c = pos_[tri_[f][2]];
      const Vec n = cross(b - a, c - a);
      const double len = std::sqrt(norm2(n));
      if (!(len > 0)) continue;
      // Weighted by area: marching cubes' triangles vary in size by orders of magnitude.
      const double w = 0.5 * len;
      const Vec u = n * (1 / len);
      const double dd = -dot(u, a);
      const Quadric q{u[0] * u[0], u[0] * u[1], u[0] * u[2], u[0] * dd, u[1] * u[1],
                      u[1] * u[2], u[1] * dd,   u[2] * u[2], u[2] * dd, dd * dd};
      for (std::uint32_t v : tri_[f])
        for (int k = 0; k < 10; ++k) quadric_[v][k] += w * q[k];
    }
    alive_.assign(nv, 1);
    version_.assign(nv, 0);
    head_.assign(nt, -1);
    next_.assign(nv, -1);
    for (std::uint32_t v = 0; v < nv; ++v) {
      const std::uint32_t f = vtri_[v].front();
      next_[v] = head_[f];
      head_[f] = std::int32_t(v);
    }
  }

  Mesh run() {
    for (std::uint32_t v = 0; v < pos_.size(); ++v) push(v);
    std::vector<Candidate> cands;
    while (!heap_.empty()) {
      const HeapEntry e = heap_.top();
      heap_.pop();
      if (!alive_[e.vertex] || version_[e.vertex] != e.version) continue;
      candidates(e.vertex, cands);
      std::sort(cands.begin(), cands.end(),
                [](const Candidate& x, const Candidate& y) { return x.cost != y.cost ? x.cost < y.cost : x.other < y.other; });
      for (const Candidate& c : cands)
        if (try_collapse(e.vertex, c.other, c.position)) break;
    }
    return output();
  }

 private:
  struct Candidate {
    std::uint32_t other;
    Vec position;
    double cost;
  };

  static double grid_cell(const Mesh& m, double d) {
    double sum = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < m.triangles.size(); i += 1 + m.triangles.size() / 4096, ++n) {
      const Tri& t = m.triangles[i];
      sum += std::sqrt(norm2(m.vertices[t[1]] - m.vertices[t[0]]));
    }
    const double edge = n ? sum / n : 1.0;
    // Cells about one triangle across and no smaller than the search radius: a query visits at most 8.
    return std::max({edge, d, 1e-6});
  }

  void check_closed_manifold() const {
    // Closed, manifold and consistently oriented: around each vertex, every edge leaving it (v -> w in one
    // of its triangles) is used once, and once the other way (w -> v).
    std::vector<std::uint32_t> out, in;
    for (std::uint32_t v = 0; v < vtri_.size(); ++v) {
      if (vtri_[v].empty())
        throw std::invalid_argument("simplify: vertex " + std::to_string(v) + " is in no triangle");
      out.clear();
      in.clear();
      for (std::uint32_t f : vtri_[v]) {
        const Tri& t = tri_[f];
        const int k = t[0] == v ? 0 : t[1] == v ? 1 : 2;
        out.push_back(t[(k + 1) % 3]);
        in.push_back(t[(k + 2) % 3]);
      }
      std::sort(out.begin(), out.end());
      std::sort(in.begin(), in.end());
      if (out != in || std::adjacent_find(out.begin(), out.end()) != out.end())
        throw std::invalid_argument("simplify: the mesh is not closed and manifold around vertex " +
                                    std::to_string(v) +
                                    " (an edge not in exactly two consistently oriented triangles)");
    }
  }

  void neighbours(std::uint32_t v, std::vector<std::uint32_t>& out) const {
    out.clear();
    for (std::uint32_t f : vtri_[v])
      for (std::uint32_t w : tri_[f])
        if (w != v) out.push_back(w);
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
  }

  // Where the merged vertex goes: the quadric's minimum when it is well-conditioned, else the best of the
  // endpoints and the midpoint.
  Candidate place(std::uint32_t a, std::uint32_t b) const {
    Quadric q;
    for (int k = 0; k < 10; ++k) q[k] = quadric_[a][k] + quadric_[b][k];
    const Vec &pa = pos_[a], &pb = pos_[b];
    const double A[3][3] = {{q[0], q[1], q[2]}, {q[1], q[4], q[5]}, {q[2], q[5], q[7]}};
    const double r[3] = {-q[3], -q[6], -q[8]};
    const double det = A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) -
                       A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0]) +
                       A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]);
    const double tr = A[0][0] + A[1][1] + A[2][2];
    Candidate best{b, pa, std::numeric_limits<double>::infinity()};
    auto consider = [&](const Vec& p) {
      const double c = quadric_cost(q, p);
      if (c < best.cost) best.position = p, best.cost = c;
    };
    if (std::abs(det) > 1e-6 * tr * tr * tr) {
      Vec x;
      for (int i = 0; i < 3; ++i) {
        double M[3][3];
        for (int rr = 0; rr < 3; ++rr)
          for (int cc = 0; cc < 3; ++cc) M[rr][cc] = cc == i ? r[rr] : A[rr][cc];
        x[i] = (M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) - M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
                M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0])) /
               det;
      }
      // Far from the edge the plane quadrics extrapolate: keep the point near the edge it replaces.
      const double l2 = norm2(pb - pa);
      if (dist2_point_segment(x, pa, pb) <= l2) consider(x);
    }
    consider(pa);
    consider(pb);
    consider((pa + pb) * 0.5);
    best.cost = std::max(best.cost, 0.0);
    return best;
  }

  void candidates(std::uint32_t v, std::vector<Candidate>& out) {
    neighbours(v, scratch_);
    out.clear();
    for (std::uint32_t w : scratch_) out.push_back(place(v, w));
  }

  void push(std::uint32_t v) {
    neighbours(v, scratch_);
    double best = std::numeric_limits<double>::infinity();
    for (std::uint32_t w : scratch_) best = std::min(best, place(v, w).cost);
    heap_.push({float(best), v, version_[v]});
  }

  // Whether every point of triangle abc is within d_ of the input (see the header). False also when the
  // check would need more than budget_ pieces.
  bool within_bound(const Vec& a, const Vec& b, const Vec& c) {
    stack_.clear();
    stack_.push_back({{a, b, c}});
    int checks = 0;
    while (!stack_.empty()) {
      const Piece t = stack_.back();
      stack_.pop_back();
      const Vec m = (t.p[0] + t.p[1] + t.p[2]) * (1.0 / 3);
      const double rho =
          std::sqrt(std::max({norm2(t.p[0] - m), norm2(t.p[1] - m), norm2(t.p[2] - m)}));
      const auto test = grid_.piece(t.p, m, d_);
      if (test.covered) continue;
      if (!(test.centroid <= d_)) return false;  // the centroid itself is beyond the bound
      if (test.centroid + rho <= d_) continue;    // 1-Lipschitz: every point of the piece is within
      if (++checks > budget_ || rho < 1e-3 * d_) return false;
      const Vec ab = (t.p[0] + t.p[1]) * 0.5, bc = (t.p[1] + t.p[2]) * 0.5, ca = (t.p[2] + t.p[0]) * 0.5;
      stack_.push_back({{t.p[0], ab, ca}});
      stack_.push_back({{ab, t.p[1], bc}});
      stack_.push_back({{ca, bc, t.p[2]}});
      stack_.push_back({{ab, bc, ca}});
    }
    return true;
  }

  // Collapses edge (a, b) into a at p when every check passes.
  bool try_collapse(std::uint32_t a, std::uint32_t b, const Vec& p) {
    const auto &fa = vtri_[a], &fb = vtri_[b];
    std::uint32_t shared[2], ns = 0, opposite[2];
    for (std::uint32_t f : fa) {
      const Tri& t = tri_[f];
      if (t[0] == b || t[1] == b || t[2] == b) {
        if (ns == 2) return reject_topology();
        opposite[ns] = t[0] != a && t[0] != b ? t[0] : t[1] != a && t[1] != b ? t[1] : t[2];
        shared[ns++] = f;
      }
    }
    if (ns != 2) return reject_topology();
    // Link condition: a and b have exactly the two opposite vertices as common neighbours; otherwise the
    // collapse would make an edge of three triangles or pinch the surface.
    neighbours(a, na_);
    neighbours(b, nb_);
    std::size_t common = 0;
    for (std::size_t i = 0, j = 0; i < na_.size() && j < nb_.size();) {
      if (na_[i] < nb_[j]) ++i;
      else if (nb_[j] < na_[i]) ++j;
      else ++common, ++i, ++j;
    }
    if (common != 2) return reject_topology();
    // An opposite vertex of valence 3 would be left on two triangles back to back (a tetrahedron's end).
    if (vtri_[opposite[0]].size() <= 3 || vtri_[opposite[1]].size() <= 3) return reject_topology();

    // The new ring: every other triangle of a and b with p in place of a or b.
    ring_.clear();
    ring_faces_.clear();
    for (const auto* list : {&fa, &fb})
      for (std::uint32_t f : *list) {
        if (f == shared[0] || f == shared[1]) continue;
        const Tri& t = tri_[f];
        std::array<Vec, 3> q;
        for (int k = 0; k < 3; ++k) q[k] = t[k] == a || t[k] == b ? p : pos_[t[k]];
        const Vec n_old = cross(pos_[t[1]] - pos_[t[0]], pos_[t[2]] - pos_[t[0]]);
        const Vec n_new = cross(q[1] - q[0], q[2] - q[0]);
        const double longest = std::max({norm2(q[1] - q[0]), norm2(q[2] - q[1]), norm2(q[0] - q[2])});
        // Flipped, or so thin that its normal (and its float-rounded area) would be noise.
        if (!(dot(n_old, n_new) > 0) || !(std::sqrt(norm2(n_new)) > 1e-4 * longest)) return reject_topology();
        ring_.push_back(q);
        ring_faces_.push_back(f);
      }

    // The merged vertex's normal, and the shading it gives: POV-Ray interpolates vertex normals across a
    // triangle, so an edge whose ends' normals differ by more than max_normal_angle would smear the shading
    // of a crease or a tight bend over the whole (now larger) triangle.
    if (!nrm_.empty()) {
      const Vec pa = pos_[a], ab = pos_[b] - pa;
      const double l = norm2(ab);
      const double t = l > 0 ? std::clamp(dot(p - pa, ab) / l, 0.0, 1.0) : 0.0;
      const auto &n0 = nrm_[a], &n1 = nrm_[b];
      const Vec n{(1 - t) * n0[0] + t * n1[0], (1 - t) * n0[1] + t * n1[1], (1 - t) * n0[2] + t * n1[2]};
      const double len = std::sqrt(norm2(n));
      merged_normal_ = len > 0 ? std::array<float, 3>{float(n[0] / len), float(n[1] / len), float(n[2] / len)}
                               : nrm_[a];
      const Vec m{merged_normal_[0], merged_normal_[1], merged_normal_[2]};
      for (std::uint32_t w : na_)
        if (w != b && dot(m, Vec{nrm_[w][0], nrm_[w][1], nrm_[w][2]}) < cos_normal_) return reject_normal();
      for (std::uint32_t w : nb_)
        if (w != a && dot(m, Vec{nrm_[w][0], nrm_[w][1], nrm_[w][2]}) < cos_normal_) return reject_normal();
    }

    // The merged vertex is a point of the new surface: when it is beyond the bound, nothing else needs a look.
    if (!(grid_.distance(p, d_, d_) <= d_)) return reject_distance();
    for (const auto& q : ring_)
      if (!(grid_.distance((q[0] + q[1] + q[2]) * (1.0 / 3), d_, d_) <= d_)) return reject_distance();

    // Every input vertex of the triangles that change stays within the bound of one new triangle.
    gathered_.clear();
    for (const auto* list : {&fa, &fb})
      for (std::uint32_t f : *list) {
        if (list == &fb && (f == shared[0] || f == shared[1])) continue;  // gathered with a's
        for (std::int32_t v = head_[f]; v >= 0; v = next_[v]) gathered_.push_back(std::uint32_t(v));
      }
    assigned_.resize(gathered_.size());
    const double d2max = d_ * d_;
    for (std::size_t i = 0; i < gathered_.size(); ++i) {
      const Vec& x = in_.vertices[gathered_[i]];
      double best = std::numeric_limits<double>::infinity();
      std::size_t at = 0;
      for (std::size_t r = 0; r < ring_.size(); ++r) {
        const double d2 = dist2_point_triangle(x, ring_[r][0], ring_[r][1], ring_[r][2]);
        if (d2 < best) best = d2, at = r;
      }
      if (!(best <= d2max)) return reject_distance();
      assigned_[i] = ring_faces_[at];
    }
    // Every point of every new triangle within the bound of the input.
    for (const auto& q : ring_)
      if (!within_bound(q[0], q[1], q[2])) return reject_distance();

    commit(a, b, p, shared, opposite);
    return true;
  }

  bool reject_topology() {
    ++stats_.rejected_topology;
    return false;
  }
  bool reject_normal() {
    ++stats_.rejected_normal;
    return false;
  }
  bool reject_distance() {
    ++stats_.rejected_distance;
    return false;
  }

  void commit(std::uint32_t a, std::uint32_t b, const Vec& p, const std::uint32_t shared[2],
              const std::uint32_t opposite[2]) {
    for (int s = 0; s < 2; ++s) {
      tri_alive_[shared[s]] = 0;
      auto& l = vtri_[opposite[s]];
      l.erase(std::find(l.begin(), l.end(), shared[s]));
    }
    std::vector<std::uint32_t> merged;
    merged.reserve(vtri_[a].size() + vtri_[b].size());
    for (const auto* list : {&vtri_[a], &vtri_[b]})
      for (std::uint32_t f : *list) {
        head_[f] = -1;
        if (f == shared[0] || f == shared[1]) continue;
        for (auto& v : tri_[f])
          if (v == b) v = a;
        merged.push_back(f);
      }
    for (std::size_t i = 0; i < gathered_.size(); ++i) {
      next_[gathered_[i]] = head_[assigned_[i]];
      head_[assigned_[i]] = std::int32_t(gathered_[i]);
    }
    if (!nrm_.empty()) nrm_[a] = merged_normal_;
    pos_[a] = p;
    for (int k = 0; k < 10; ++k) quadric_[a][k] += quadric_[b][k];
    vtri_[a] = std::move(merged);
    vtri_[b].clear();
    vtri_[b].shrink_to_fit();
    alive_[b] = 0;
    ++stats_.collapses;
    // a moved: its edges' costs changed, and so did the best edge of each neighbour.
    neighbours(a, touched_);
    touched_.push_back(a);
    for (std::uint32_t v : touched_) {
      ++version_[v];
      push(v);
    }
  }

  Mesh output() const {
    Mesh out;
    out.non_finite_samples = in_.non_finite_samples;
    std::vector<std::uint32_t> index(pos_.size(), 0);
    for (std::uint32_t v = 0; v < pos_.size(); ++v)
      if (alive_[v]) {
        index[v] = std::uint32_t(out.vertices.size());
        out.vertices.push_back(pos_[v]);
        if (!nrm_.empty()) out.normals.push_back(nrm_[v]);
      }
    for (std::size_t f = 0; f < tri_.size(); ++f)
      if (tri_alive_[f]) out.triangles.push_back({index[tri_[f][0]], index[tri_[f][1]], index[tri_[f][2]]});
    return out;
  }

  const Mesh& in_;
  const double d_;
  const int budget_;
  const double cos_normal_;
  SimplifyStats& stats_;
  std::vector<Vec> pos_;
  std::vector<std::array<float, 3>> nrm_;
  std::vector<Tri> tri_;
  TriangleGrid grid_;
  std::vector<char> tri_alive_, alive_;
  std::vector<std::vector<std::uint32_t>> vtri_;
  std::vector<Quadric> quadric_;
  std::vector<std::uint32_t> version_;
  // Each input vertex belongs to one output triangle within the bound: lists through next_, from head_.
  std::vector<std::int32_t> head_, next_;
  std::priority_queue<HeapEntry> heap_;
  // Scratch, kept to avoid reallocation.
  std::vector<std::uint32_t> scratch_, na_, nb_, touched_, gathered_, assigned_, ring_faces_;
  std::vector<std::array<Vec, 3>> ring_;
  struct Piece {
    Vec p[3];
  };
  std::vector<Piece> stack_;
  std::array<float, 3> merged_normal_{};
};

}  // namespace

Mesh simplify(const Mesh& mesh, const SimplifyOptions& options, SimplifyStats* stats) {
  if (!std::isfinite(options.max_distance) || options.max_distance < 0)
    throw std::invalid_argument("simplify: max_distance must be finite and >= 0, got " +
                                std::to_string(options.max_distance));
  if (!(options.max_normal_angle > 0 && options.max_normal_angle <= 180))
    throw std::invalid_argument("simplify: max_normal_angle must be in (0, 180] degrees, got " +
                                std::to_string(options.max_normal_angle));
  if (options.max_checks_per_triangle < 1)
    throw std::invalid_argument("simplify: max_checks_per_triangle must be >= 1, got " +
                                std::to_string(options.max_checks_per_triangle));
  if (!mesh.normals.empty() && mesh.normals.size() != mesh.vertices.size())
    throw std::invalid_argument("simplify: " + std::to_string(mesh.normals.size()) + " normals for " +
                                std::to_string(mesh.vertices.size()) + " vertices");
  for (const auto& t : mesh.triangles)
    for (std::uint32_t v : t)
      if (v >= mesh.vertices.size())
        throw std::invalid_argument("simplify: triangle index " + std::to_string(v) + " beyond " +
                                    std::to_string(mesh.vertices.size()) + " vertices");
  SimplifyStats local;
  SimplifyStats& s = stats ? *stats : local;
  s = SimplifyStats{};
  s.triangles_in = s.triangles_out = mesh.triangles.size();
  if (options.max_distance == 0 || mesh.empty()) return mesh;
  Simplifier simplifier(mesh, options, s);
  Mesh out = simplifier.run();
  s.triangles_out = out.triangles.size();
  return out;
}

}  // namespace povstream::mesh
