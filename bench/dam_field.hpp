#pragma once
// The fill-level field bench_surface_band and bench_surface_stage both measure: dam-like, the interface one
// or two cells thick, every other cell exactly 0 or 1, as a free-surface LBM keeps it.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "povstream/adaptor.h"
#include "povstream/config/povray_config.hpp"

namespace povstream::bench {

// A breaking dam at time `t` (0..1) on an n^3 domain, float32, x fastest.
inline std::vector<float> dam(int n, double t) {
  std::vector<float> f(std::size_t(n) * n * n, 0.f);
  const double front = n * (0.35 + 0.4 * t), top = n * (0.6 - 0.25 * t);
  for (int k = 1; k <= n; ++k)
    for (int j = 1; j <= n; ++j)
      for (int i = 1; i <= n; ++i) {
        const double x = i - 0.5, y = j - 0.5, z = k - 0.5;
        const double h = top * (1 - 0.5 * std::max(0.0, x - 0.3 * n) / n) + 2.0 * std::sin(0.15 * y + 5 * t);
        const double col = std::min(std::clamp(front - x + 0.5, 0.0, 1.0), std::clamp(h - z + 0.5, 0.0, 1.0));
        double drop = 0;
        for (int d = 0; d < 6; ++d) {
          const double cx = n * (0.5 + 0.07 * d), cy = n * (0.15 + 0.13 * d), cz = n * (0.75 - 0.05 * d);
          const double r = 2 + d % 3,
                       dist = std::sqrt((x - cx) * (x - cx) + (y - cy) * (y - cy) + (z - cz) * (z - cz));
          drop = std::max(drop, std::clamp(r - dist + 0.5, 0.0, 1.0));
        }
        f[(std::size_t(k - 1) * n + (j - 1)) * n + (i - 1)] = float(std::max(col, drop));
      }
  return f;
}

// The patch of `f` (n^3 cells, float32, x fastest) over the cells of `b`, as a solver passes it to
// povstream_put_fill_levels.
inline povstream_patch cube_patch(const std::vector<float>& f, int n, const config::CellBox& b) {
  povstream_patch p{};
  for (int a = 0; a < 3; ++a) p.lo[a] = b.lo[a], p.hi[a] = b.hi[a];
  p.data = f.data() + (std::size_t(b.lo[2] - 1) * n + (b.lo[1] - 1)) * n + (b.lo[0] - 1);
  p.type = POVSTREAM_FLOAT32;
  p.components = 1;
  p.stride_x = 1;
  p.stride_y = n;
  p.stride_z = std::int64_t(n) * n;
  return p;
}

}  // namespace povstream::bench
