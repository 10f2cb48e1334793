// The CellField builder: a 3-D selection mask to few large boxes (cellfield.hpp says when that is exact).
#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "povstream/scene/cellfield.hpp"

namespace povstream::scene {

namespace {

struct Dims {
  std::size_t x, y, z;
  std::size_t at(std::size_t i, std::size_t j, std::size_t k) const { return (k * y + j) * x + i; }
};

Dims dims_of(const config::CellBox& box) {
  const auto s = box.size();
  return {std::size_t(s[0]), std::size_t(s[1]), std::size_t(s[2])};
}

// Sets bit 1 of st for the cells enclosed on all six sides by selected cells of the mask; cells on the
// box's faces never are (what lies outside the box is not known here, so it counts as empty).
void mark_enclosed(const std::uint8_t* m, const Dims& d, std::uint8_t* st) {
  if (d.x < 3 || d.y < 3 || d.z < 3) return;
  const std::size_t sy = d.x, sz = d.x * d.y;
  for (std::size_t k = 1; k + 1 < d.z; ++k)
    for (std::size_t j = 1; j + 1 < d.y; ++j) {
      const std::size_t row = d.at(0, j, k);
      for (std::size_t i = 1; i + 1 < d.x; ++i) {
        const std::size_t c = row + i;
        st[c] |= (m[c] & m[c - 1] & m[c + 1] & m[c - sy] & m[c + sy] & m[c - sz] & m[c + sz]) << 1;
      }
    }
}

config::CellBox global_box(const config::CellBox& box, std::size_t i0, std::size_t j0, std::size_t k0,
                           std::size_t i1, std::size_t j1, std::size_t k1) {
  config::CellBox b;
  b.lo = {box.lo[0] + int(i0), box.lo[1] + int(j0), box.lo[2] + int(k0)};
  b.hi = {box.lo[0] + int(i1), box.lo[1] + int(j1), box.lo[2] + int(k1)};
  return b;
}

}  // namespace

CellGeometry build_cell_geometry(const std::uint8_t* mask, const config::CellBox& box,
                                 const CellBuildOptions& o) {
  CellGeometry g;
  if (box.empty()) return g;
  const Dims d = dims_of(box);
  const std::size_t n = d.x * d.y * d.z;
  for (std::size_t c = 0; c < n; ++c) {
    if (mask[c] > 1)
      throw std::invalid_argument("cell mask byte " + std::to_string(c) + " is " + std::to_string(mask[c]) +
                                  ", not 0 or 1");
    g.cells += mask[c];
  }
  // Per cell: bit 0 selected and not yet covered by a box, bit 1 enclosed (one array: the masks are large).
  std::vector<std::uint8_t> st(mask, mask + n);
  if (o.cull_hidden) mark_enclosed(mask, d, st.data());

  if (!o.merge) {
    g.boxes.reserve(g.cells);
    for (std::size_t k = 0; k < d.z; ++k)
      for (std::size_t j = 0; j < d.y; ++j)
        for (std::size_t i = 0; i < d.x; ++i) {
          const std::size_t c = d.at(i, j, k);
          if (!mask[c]) continue;
          if (st[c] & 2) {
            ++g.hidden;
            continue;
          }
          g.boxes.push_back(global_box(box, i, j, k, i, j, k));
        }
    return g;
  }

  // Greedy maximal boxes: from each cell that must be drawn and is not yet covered, grow the box one
  // axis after the other while the next slab is all selected, over covered cells too (boxes of an
  // opaque union may overlap: a face inside another box is never seen); of the six axis orders the
  // largest box wins. Enclosed cells never start a box but may be covered by one.
  const std::size_t lim[3] = {d.x, d.y, d.z};
  auto slab_selected = [&](const std::size_t* lo, const std::size_t* hi, int axis, std::size_t at) {
    std::size_t l[3] = {lo[0], lo[1], lo[2]}, h[3] = {hi[0], hi[1], hi[2]};
    l[axis] = h[axis] = at;
    for (std::size_t k = l[2]; k <= h[2]; ++k)
      for (std::size_t j = l[1]; j <= h[1]; ++j) {
        const std::uint8_t* p = mask + d.at(l[0], j, k);
        for (std::size_t i = 0; i <= h[0] - l[0]; ++i)
          if (!p[i]) return false;
      }
    return true;
  };
  static const int kOrders[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (std::size_t k = 0; k < d.z; ++k)
    for (std::size_t j = 0; j < d.y; ++j)
      for (std::size_t i = 0; i < d.x; ++i) {
        const std::size_t c = d.at(i, j, k);
        if (st[c] != 1) continue;  // covered, unselected, or enclosed
        const std::size_t lo[3] = {i, j, k};
        std::size_t best[3] = {i, j, k};
        std::size_t best_volume = 0;
        for (const auto& order : kOrders) {
          std::size_t hi[3] = {i, j, k};
          for (int a : order)
            while (hi[a] + 1 < lim[a] && slab_selected(lo, hi, a, hi[a] + 1)) ++hi[a];
          const std::size_t v = (hi[0] - i + 1) * (hi[1] - j + 1) * (hi[2] - k + 1);
          if (v > best_volume) {
            best_volume = v;
            std::copy(hi, hi + 3, best);
          }
        }
        for (std::size_t kk = k; kk <= best[2]; ++kk)
          for (std::size_t jj = j; jj <= best[1]; ++jj)
            std::memset(st.data() + d.at(i, jj, kk), 0, best[0] - i + 1);
        g.boxes.push_back(global_box(box, i, j, k, best[0], best[1], best[2]));
      }
  for (std::size_t c = 0; c < n; ++c) g.hidden += st[c] & 1;  // enclosed cells no box reached
  return g;
}

std::vector<CellEdge> cell_edges(const std::uint8_t* mask, const config::CellBox& box) {
  std::vector<CellEdge> edges;
  if (box.empty()) return edges;
  const Dims d = dims_of(box);
  const std::size_t n[3] = {d.x, d.y, d.z};
  // Cell (i,j,k) or 0 outside the box.
  auto sel = [&](long i, long j, long k) {
    if (i < 0 || j < 0 || k < 0 || i >= long(d.x) || j >= long(d.y) || k >= long(d.z)) return false;
    return mask[d.at(i, j, k)] != 0;
  };
  for (int axis = 0; axis < 3; ++axis) {
    // An edge along `axis` from lattice point p (local, 0..n) is shared by the four cells around it
    // in the two other axes; it is drawn if any of them is selected.
    const int a = (axis + 1) % 3, b = (axis + 2) % 3;
    std::size_t lim[3] = {n[0] + 1, n[1] + 1, n[2] + 1};
    lim[axis] = n[axis];
    for (std::size_t k = 0; k < lim[2]; ++k)
      for (std::size_t j = 0; j < lim[1]; ++j)
        for (std::size_t i = 0; i < lim[0]; ++i) {
          long p[3] = {long(i), long(j), long(k)};
          bool any = false;
          for (int da = -1; da <= 0 && !any; ++da)
            for (int db = -1; db <= 0 && !any; ++db) {
              long c[3] = {p[0], p[1], p[2]};
              c[a] += da;
              c[b] += db;
              any = sel(c[0], c[1], c[2]);
            }
          if (any)
            edges.push_back({{box.lo[0] - 1 + int(i), box.lo[1] - 1 + int(j), box.lo[2] - 1 + int(k)}, axis});
        }
  }
  return edges;
}

}  // namespace povstream::scene
