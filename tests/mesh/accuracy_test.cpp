// Vertex and normal accuracy against analytic spheres (the tables in docs/BENCHMARKS.md come from
// bench_mesh_accuracy; these are the bounds the mesher must keep).
#include <gtest/gtest.h>

#include <cmath>

#include "check.hpp"
#include "fields.hpp"

namespace povstream::mesh {
namespace {

using test::check;
using test::view;

double max_vertex_error(const Mesh& m, std::array<double, 3> c, double r) {
  double worst = 0;
  for (const auto& p : m.vertices)
    worst = std::max(worst, std::abs(std::sqrt(std::pow(p[0] - c[0], 2) + std::pow(p[1] - c[1], 2) +
                                               std::pow(p[2] - c[2], 2)) -
                                     r));
  return worst;
}

double rms_normal_error(const Mesh& m, std::array<double, 3> c) {
  double sum = 0;
  for (std::size_t i = 0; i < m.vertices.size(); ++i)
    sum += std::pow(test::normal_error_deg(m.normals[i], m.vertices[i], c), 2);
  return std::sqrt(sum / m.vertices.size());
}

TEST(Accuracy, SignedDistanceSphereKeepsTheLinearInterpolationBound) {
  // Linear interpolation of a distance along an edge of length h errs by at most h^2 / (8 R).
  for (double r : {5.3, 9.7, 15.1}) {
    const int n = int(2 * r + 6);
    const std::array<double, 3> c{n / 2.0 + 0.13, n / 2.0 - 0.21, n / 2.0 + 0.05};
    const auto v = test::sphere_distance({n, n, n}, c, r, 0.0);
    ExtractOptions o;
    o.iso = 0.0;
    const auto m = extract(view(v, {n, n, n}), o);
    EXPECT_TRUE(check(m).closed());
    EXPECT_LE(max_vertex_error(m, c, r), 1.0 / (8 * r) + 1e-9) << "R " << r;
    const double exact = 4.0 / 3 * M_PI * r * r * r;
    EXPECT_NEAR(check(m).volume / exact, 1.0, 3.0 / r / r) << "R " << r;
  }
}

TEST(Accuracy, FillLevelSphereNormalsFromTheSobelGradientBeatCentralDifferences) {
  const int n = 32;
  const std::array<double, 3> c{16.2, 15.9, 16.1};
  const double r = 10;
  const auto fill = test::sphere_fill({n, n, n}, c, r);
  const auto m = extract(view(fill, {n, n, n}), {});
  ASSERT_TRUE(check(m).closed());
  const double sobel = rms_normal_error(m, c);
  // Central differences at the edge's two samples, interpolated the same way.
  Mesh central = m;
  auto value = [&](int x, int y, int z) {
    if (x < 0 || y < 0 || z < 0 || x >= n || y >= n || z >= n) return 0.0;
    return fill[x + n * (y + n * std::size_t(z))];
  };
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    const auto& p = m.vertices[i];
    int a[3], axis = 0;
    double t = 0;
    for (int k = 0; k < 3; ++k) {
      const double s = p[k] - 0.5;
      a[k] = int(std::floor(s));
      if (s != a[k]) axis = k, t = s - a[k];
    }
    double g[3] = {0, 0, 0};
    for (int e = 0; e < 2; ++e) {
      int q[3] = {a[0], a[1], a[2]};
      q[axis] += e;
      const double w = e ? t : 1 - t;
      g[0] += w * (value(q[0] + 1, q[1], q[2]) - value(q[0] - 1, q[1], q[2]));
      g[1] += w * (value(q[0], q[1] + 1, q[2]) - value(q[0], q[1] - 1, q[2]));
      g[2] += w * (value(q[0], q[1], q[2] + 1) - value(q[0], q[1], q[2] - 1));
    }
    const double len = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
    central.normals[i] = {float(-g[0] / len), float(-g[1] / len), float(-g[2] / len)};
  }
  const double cd = rms_normal_error(central, c);
  EXPECT_LT(sobel, 2.0);
  EXPECT_LT(sobel, 0.5 * cd) << "Sobel " << sobel << " deg, central differences " << cd << " deg";
  // Every normal points outward.
  for (std::size_t i = 0; i < m.vertices.size(); ++i)
    EXPECT_LT(test::normal_error_deg(m.normals[i], m.vertices[i], c), 30);
}

TEST(Accuracy, GivenNormalsAreInterpolatedAndOrientedOutward) {
  const int n = 24;
  const std::array<double, 3> c{12.1, 11.8, 12.3};
  const auto fill = test::sphere_fill({n, n, n}, c, 7.5);
  // The analytic normal at each sample, pointing INTO the liquid (one common solver convention).
  std::vector<float> normals(3 * fill.size());
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double d[3] = {x + 0.5 - c[0], y + 0.5 - c[1], z + 0.5 - c[2]};
        const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        for (int k = 0; k < 3; ++k) normals[3 * (x + n * (y + n * std::size_t(z))) + k] = float(-d[k] / len);
      }
  ExtractOptions o;
  o.normals = NormalSource::Given;
  o.given_normals = normals.data();
  const auto m = extract(view(fill, {n, n, n}), o);
  ASSERT_TRUE(check(m).closed());
  EXPECT_LT(rms_normal_error(m, c), 1.0);
  // The other convention (out of the liquid) gives the same normals.
  for (float& x : normals) x = -x;
  const auto out = extract(view(fill, {n, n, n}), o);
  EXPECT_EQ(out.normals, m.normals);
  // NaN normals fall back to the faces' normals: finite and outward.
  std::fill(normals.begin(), normals.end(), std::nanf(""));
  const auto f = extract(view(fill, {n, n, n}), o);
  EXPECT_EQ(check(f).non_finite, 0u);
  EXPECT_LT(rms_normal_error(f, c), 10.0);
}

TEST(Accuracy, NormalsOffWritesNone) {
  const auto fill = test::sphere_fill({10, 10, 10}, {5, 5, 5}, 3);
  ExtractOptions o;
  o.normals = NormalSource::None;
  const auto m = extract(view(fill, {10, 10, 10}), o);
  EXPECT_FALSE(m.empty());
  EXPECT_TRUE(m.normals.empty());
  EXPECT_EQ(mesh2_sdl(m).find("normal_vectors"), std::string::npos);
}

}  // namespace
}  // namespace povstream::mesh
