#include "case_table.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace povstream::mesh::detail {
namespace {

int edge_between(int a, int b) {
  for (int e = 0; e < 12; ++e)
    if ((kEdgeCorners[e][0] == a && kEdgeCorners[e][1] == b) ||
        (kEdgeCorners[e][0] == b && kEdgeCorners[e][1] == a))
      return e;
  throw std::logic_error("mesh: corners " + std::to_string(a) + " and " + std::to_string(b) +
                         " share no edge");
}

// The four corners of face (axis a, side s) counter-clockwise seen from outside the cube.
std::array<int, 4> face_corners(int a, int s) {
  const int u = (a + 1) % 3, v = (a + 2) % 3;  // u x v = +e_a
  auto corner = [&](int cu, int cv) { return (s << a) | (cu << u) | (cv << v); };
  if (s == 1) return {corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)};
  return {corner(0, 0), corner(0, 1), corner(1, 1), corner(1, 0)};
}

// Bit f set when edge e lies on face f (f = 2 * axis + side).
std::array<int, 12> edge_faces() {
  std::array<int, 12> faces{};
  for (int f = 0; f < 6; ++f) {
    const auto c = face_corners(f / 2, f % 2);
    for (int k = 0; k < 4; ++k) faces[edge_between(c[k], c[(k + 1) % 4])] |= 1 << f;
  }
  return faces;
}

std::array<double, 3> edge_midpoint(int e) {
  std::array<double, 3> p{};
  for (int i = 0; i < 3; ++i)
    p[i] = 0.5 * (((kEdgeCorners[e][0] >> i) & 1) + ((kEdgeCorners[e][1] >> i) & 1));
  return p;
}

CubeCase build_case(int inside) {
  auto in = [&](int c) { return (inside >> c) & 1; };
  // next[A] = B: the cut of a face from the crossing where its counter-clockwise walk enters an inside run
  // to the crossing where it leaves it (inside on the cut's right, seen from outside).
  int next[12];
  for (int& n : next) n = -1;
  CubeCase out;
  for (int f = 0; f < 6; ++f) {
    const auto c = face_corners(f / 2, f % 2);
    for (int k = 0; k < 4; ++k) {
      if (!in(c[k]) || in(c[(k + 3) % 4])) continue;  // c[k] starts an inside run
      int end = k;
      while (in(c[(end + 1) % 4])) end = (end + 1) % 4;
      const int a = edge_between(c[(k + 3) % 4], c[k]);
      const int b = edge_between(c[end], c[(end + 1) % 4]);
      if (next[a] != -1) throw std::logic_error("mesh: edge cut twice");
      next[a] = b;
    }
  }
  for (int e = 0; e < 12; ++e)
    if (in(kEdgeCorners[e][0]) != in(kEdgeCorners[e][1])) out.edges |= 1 << e;
  static const auto faces = edge_faces();
  bool used[12] = {};
  for (int start = 0; start < 12; ++start) {
    if (next[start] == -1 || used[start]) continue;
    std::vector<int> loop;
    for (int e = start; !used[e]; e = next[e]) {
      if (next[e] == -1) throw std::logic_error("mesh: open loop");
      used[e] = true;
      loop.push_back(e);
    }
    const int n = static_cast<int>(loop.size());
    // Chord weights: a chord between two vertices of one face is forbidden; otherwise its length between
    // the edge midpoints, so the triangulation prefers short chords (well-shaped triangles).
    auto weight = [&](int i, int j) {
      if (j == i + 1 || (i == 0 && j == n - 1)) return 0.0;
      if (faces[loop[i]] & faces[loop[j]]) return std::numeric_limits<double>::infinity();
      const auto p = edge_midpoint(loop[i]), q = edge_midpoint(loop[j]);
      return std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                       (p[2] - q[2]) * (p[2] - q[2]));
    };
    std::vector<std::vector<double>> cost(n, std::vector<double>(n, 0.0));
    std::vector<std::vector<int>> split(n, std::vector<int>(n, -1));
    for (int len = 2; len < n; ++len)
      for (int i = 0; i + len < n; ++i) {
        const int j = i + len;
        cost[i][j] = std::numeric_limits<double>::infinity();
        for (int k = i + 1; k < j; ++k) {
          const double c = cost[i][k] + cost[k][j] + weight(i, k) + weight(k, j);
          if (c < cost[i][j]) cost[i][j] = c, split[i][j] = k;
        }
      }
    if (n < 3 || split[0][n - 1] < 0) throw std::logic_error("mesh: loop without a valid triangulation");
    std::vector<std::pair<int, int>> todo{{0, n - 1}};
    while (!todo.empty()) {
      const auto [i, j] = todo.back();
      todo.pop_back();
      if (j - i < 2) continue;
      const int k = split[i][j];
      if (out.triangles == kMaxCaseTriangles) throw std::logic_error("mesh: too many triangles");
      auto& t = out.edge[out.triangles++];
      t[0] = static_cast<std::uint8_t>(loop[i]);
      t[1] = static_cast<std::uint8_t>(loop[k]);
      t[2] = static_cast<std::uint8_t>(loop[j]);
      todo.push_back({i, k});
      todo.push_back({k, j});
    }
  }
  return out;
}

}  // namespace

const std::array<CubeCase, 256>& cube_cases() {
  static const std::array<CubeCase, 256> cases = [] {
    std::array<CubeCase, 256> c{};
    for (int i = 0; i < 256; ++i) c[i] = build_case(i);
    return c;
  }();
  return cases;
}

}  // namespace povstream::mesh::detail
