#pragma once
// Test volumes: spheres as signed distances and as fill levels (volume fractions), in samples whose
// centres are at i + 0.5 (first_cell 1).
#include <array>
#include <cmath>
#include <vector>

namespace povstream::mesh::test {

// R - |p - c| + iso: inside is value > iso.
inline std::vector<double> sphere_distance(std::array<int, 3> n, std::array<double, 3> c, double r,
                                           double iso) {
  std::vector<double> v(std::size_t(n[0]) * n[1] * n[2]);
  std::size_t i = 0;
  for (int z = 0; z < n[2]; ++z)
    for (int y = 0; y < n[1]; ++y)
      for (int x = 0; x < n[0]; ++x) {
        const double dx = x + 0.5 - c[0], dy = y + 0.5 - c[1], dz = z + 0.5 - c[2];
        v[i++] = r - std::sqrt(dx * dx + dy * dy + dz * dz) + iso;
      }
  return v;
}

// The fraction of each cell inside the sphere, from sub x sub x sub samples where the cell is cut.
inline std::vector<double> sphere_fill(std::array<int, 3> n, std::array<double, 3> c, double r, int sub = 8) {
  std::vector<double> v(std::size_t(n[0]) * n[1] * n[2]);
  std::size_t i = 0;
  for (int z = 0; z < n[2]; ++z)
    for (int y = 0; y < n[1]; ++y)
      for (int x = 0; x < n[0]; ++x, ++i) {
        const double dx = x + 0.5 - c[0], dy = y + 0.5 - c[1], dz = z + 0.5 - c[2];
        const double d = std::sqrt(dx * dx + dy * dy + dz * dz);
        if (d < r - 0.87) {
          v[i] = 1;
          continue;
        }
        if (d > r + 0.87) {
          v[i] = 0;
          continue;
        }
        int in = 0;
        for (int k = 0; k < sub; ++k)
          for (int j = 0; j < sub; ++j)
            for (int l = 0; l < sub; ++l) {
              const double px = x + (l + 0.5) / sub - c[0], py = y + (j + 0.5) / sub - c[1],
                           pz = z + (k + 0.5) / sub - c[2];
              in += px * px + py * py + pz * pz < r * r;
            }
        v[i] = double(in) / (sub * sub * sub);
      }
  return v;
}

// Angle in degrees between a unit normal and the sphere's outward normal at p.
inline double normal_error_deg(const std::array<float, 3>& n, const std::array<double, 3>& p,
                               std::array<double, 3> c) {
  const double d[3] = {p[0] - c[0], p[1] - c[1], p[2] - c[2]};
  const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  const double dot = (n[0] * d[0] + n[1] * d[1] + n[2] * d[2]) / len;
  return std::acos(std::max(-1.0, std::min(1.0, dot))) * 180 / M_PI;
}

}  // namespace povstream::mesh::test
