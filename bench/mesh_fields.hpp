#pragma once
// The volumes the mesh benchmarks time and measure: float32, x fastest, sample i centred at i + 0.5.
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

namespace povstream::bench {

// Inside positive: R - |p - c| (an exact signed distance, iso 0), sphere centred in the box.
inline std::vector<float> sphere_sdf(int n, double radius) {
  std::vector<float> v(std::size_t(n) * n * n);
  const double c = 0.5 * n;
  std::size_t i = 0;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double dx = x + 0.5 - c, dy = y + 0.5 - c, dz = z + 0.5 - c;
        v[i++] = float(radius - std::sqrt(dx * dx + dy * dy + dz * dz));
      }
  return v;
}

// A gyroid-like triply periodic field (iso 0): a surface through the whole box, `periods` cells across.
inline std::vector<float> gyroid(int n, double periods) {
  std::vector<float> v(std::size_t(n) * n * n);
  const double k = 2 * M_PI * periods / n;
  std::size_t i = 0;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double a = k * (x + 0.5), b = k * (y + 0.5), c = k * (z + 0.5);
        v[i++] = float(std::sin(a) * std::cos(b) + std::sin(b) * std::cos(c) + std::sin(c) * std::cos(a));
      }
  return v;
}

// Values exactly at the threshold 0.5 on a shell: 1 inside radius R, 0.5 within one cell of it, 0 outside.
inline std::vector<float> exact_iso_ball(int n, double radius) {
  std::vector<float> v(std::size_t(n) * n * n);
  const double c = 0.5 * n;
  std::size_t i = 0;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double dx = x + 0.5 - c, dy = y + 0.5 - c, dz = z + 0.5 - c;
        const double d = std::sqrt(dx * dx + dy * dy + dz * dz);
        v[i++] = d < radius ? 1.0f : d < radius + 1 ? 0.5f : 0.0f;
      }
  return v;
}

// Volume fractions of a sphere (centre c, radius r) in an n^3 box: sub^3 samples where a cell is cut.
inline std::vector<double> sphere_fill(int n, const double c[3], double radius, int sub) {
  std::vector<double> v(std::size_t(n) * n * n);
  std::size_t i = 0;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x, ++i) {
        const double dx = x + 0.5 - c[0], dy = y + 0.5 - c[1], dz = z + 0.5 - c[2];
        const double d = std::sqrt(dx * dx + dy * dy + dz * dz);
        if (d < radius - 0.87 || d > radius + 0.87) {
          v[i] = d < radius ? 1 : 0;
          continue;
        }
        int in = 0;
        for (int k = 0; k < sub; ++k)
          for (int j = 0; j < sub; ++j)
            for (int l = 0; l < sub; ++l) {
              const double px = x + (l + 0.5) / sub - c[0], py = y + (j + 0.5) / sub - c[1],
                           pz = z + (k + 0.5) / sub - c[2];
              in += px * px + py * py + pz * pz < radius * radius;
            }
        v[i] = double(in) / (sub * sub * sub);
      }
  return v;
}

}  // namespace povstream::bench
