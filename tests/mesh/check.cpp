#include "check.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <unordered_map>

namespace povstream::mesh::test {

std::string Topology::str() const {
  std::ostringstream s;
  s << "boundary " << boundary_edges << ", non-manifold " << non_manifold_edges << ", misoriented "
    << misoriented_edges << ", zero-area " << zero_area << ", repeated index " << repeated_index
    << ", duplicate triangles " << duplicate_triangles << ", coincident vertices " << coincident_vertices
    << ", non-finite " << non_finite << ", unused vertices " << unused_vertices << ", bad index " << bad_index
    << ", area " << area << ", volume " << volume << ", euler " << euler;
  return s.str();
}

Topology check(const Mesh& m) {
  Topology r;
  const std::size_t nv = m.vertices.size();
  std::vector<std::array<double, 3>> f(nv);  // float-rounded positions
  std::set<std::array<float, 3>> positions;
  for (std::size_t i = 0; i < nv; ++i) {
    std::array<float, 3> p{};
    for (int k = 0; k < 3; ++k) {
      if (!std::isfinite(m.vertices[i][k])) ++r.non_finite;
      p[k] = float(m.vertices[i][k]);
      f[i][k] = p[k];
    }
    if (!positions.insert(p).second) ++r.coincident_vertices;
  }
  for (const auto& n : m.normals)
    for (float c : n)
      if (!std::isfinite(c)) ++r.non_finite;
  std::unordered_map<std::uint64_t, std::pair<int, int>> edges;  // count, sum of directions
  std::set<std::array<std::uint32_t, 3>> tris;
  std::vector<char> used(nv, 0);
  for (const auto& t : m.triangles) {
    if (t[0] >= nv || t[1] >= nv || t[2] >= nv) {
      ++r.bad_index;
      continue;
    }
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) ++r.repeated_index;
    auto key = t;
    std::sort(key.begin(), key.end());
    if (!tris.insert(key).second) ++r.duplicate_triangles;
    for (int k = 0; k < 3; ++k) {
      used[t[k]] = 1;
      const std::uint32_t a = t[k], b = t[(k + 1) % 3];
      auto& e = edges[std::uint64_t(std::min(a, b)) << 32 | std::max(a, b)];
      ++e.first;
      e.second += a < b ? 1 : -1;
    }
    const auto &a = f[t[0]], &b = f[t[1]], &c = f[t[2]];
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]},
                 w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!(len > 0)) ++r.zero_area;
    r.area += 0.5 * len;
    // Exact positions for the volume (relative to vertex 0: no cancellation from large offsets).
    const auto &o = m.vertices[0], &p = m.vertices[t[0]], &q = m.vertices[t[1]], &s = m.vertices[t[2]];
    const double P[3] = {p[0] - o[0], p[1] - o[1], p[2] - o[2]},
                 Q[3] = {q[0] - o[0], q[1] - o[1], q[2] - o[2]},
                 S[3] = {s[0] - o[0], s[1] - o[1], s[2] - o[2]};
    r.volume += (P[0] * (Q[1] * S[2] - Q[2] * S[1]) - P[1] * (Q[0] * S[2] - Q[2] * S[0]) +
                 P[2] * (Q[0] * S[1] - Q[1] * S[0])) /
                6.0;
  }
  for (const auto& [key, e] : edges) {
    if (e.first == 1) ++r.boundary_edges;
    if (e.first > 2) ++r.non_manifold_edges;
    if (e.first == 2 && e.second != 0) ++r.misoriented_edges;
  }
  for (char u : used) r.unused_vertices += !u;
  r.euler = long(nv) - long(edges.size()) + long(m.triangles.size());
  return r;
}

}  // namespace povstream::mesh::test
