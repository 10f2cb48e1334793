// The hard cases of issue 11, each against the mesh's invariants (check.hpp): values exactly at the
// threshold, NaN/Inf, constant and empty fields, one-cell sheets, single-cell droplets, ambiguous faces,
// non-cubic dims and offsets, threads, the domain's walls.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "check.hpp"
#include "fields.hpp"

namespace povstream::mesh {
namespace {

using test::check;
using test::view;

std::vector<float> zeros(std::array<int, 3> d) {
  return std::vector<float>(std::size_t(d[0]) * d[1] * d[2], 0.0f);
}
std::size_t idx(std::array<int, 3> d, int x, int y, int z) {
  return x + std::size_t(d[0]) * (y + std::size_t(d[1]) * z);
}

TEST(ExactIso, RandomValuesAtTheThresholdGiveNoZeroAreaNoDuplicatesNoHoles) {
  // Half the samples exactly at iso: with vertices allowed onto samples they would coincide.
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> pick(0, 3);
  const float levels[4] = {0.0f, 0.5f, 0.5f, 1.0f};
  for (int seed = 0; seed < 30; ++seed) {
    const std::array<int, 3> d{8, 9, 7};
    auto v = zeros(d);
    for (auto& x : v) x = levels[pick(rng)];
    const auto m = extract(view(v, d), {});
    const auto t = check(m);
    EXPECT_TRUE(t.closed()) << "seed " << seed << ": " << t.str();
    EXPECT_GT(t.volume, 0);
  }
}

TEST(ExactIso, ShellAtTheThresholdAndValuesOneUlpAway) {
  const std::array<int, 3> d{24, 24, 24};
  for (const float shell : {0.5f, std::nextafter(0.5f, 1.0f), std::nextafter(0.5f, 0.0f)}) {
    auto v = zeros(d);
    for (int z = 0; z < 24; ++z)
      for (int y = 0; y < 24; ++y)
        for (int x = 0; x < 24; ++x) {
          const double r = std::sqrt(std::pow(x - 11.5, 2) + std::pow(y - 11.5, 2) + std::pow(z - 11.5, 2));
          v[idx(d, x, y, z)] = r < 7 ? 1.0f : r < 8 ? shell : 0.0f;
        }
    const auto m = extract(view(v, d), {});
    const auto t = check(m);
    EXPECT_TRUE(t.closed()) << "shell " << shell << ": " << t.str();
    // Every vertex keeps the margin from both samples of its edge.
    for (const auto& p : m.vertices) {
      int on_edge_axis = 0;
      for (int k = 0; k < 3; ++k) {
        const double f = p[k] - 0.5 - std::floor(p[k] - 0.5);  // parameter along an axis through samples
        if (f != 0) {
          ++on_edge_axis;
          EXPECT_GE(f, kEdgeMargin * (1 - 1e-9));
          EXPECT_LE(f, 1 - kEdgeMargin * (1 - 1e-9));
        }
      }
      EXPECT_EQ(on_edge_axis, 1);
    }
  }
}

TEST(ExactIso, EverythingAtTheThresholdIsEmpty) {
  const std::array<int, 3> d{5, 4, 3};
  std::vector<float> v(60, 0.5f);
  const auto m = extract(view(v, d), {});
  EXPECT_TRUE(m.empty());
  EXPECT_TRUE(m.vertices.empty());
  EXPECT_EQ(mesh2_sdl(m), "");
}

TEST(NonFinite, CountedAsGasAndNeverAVertex) {
  const std::array<int, 3> d{20, 20, 20};
  const auto fill = test::sphere_fill(d, {10, 10, 10}, 6);
  std::vector<double> bad = fill, gas = fill;
  const double specials[] = {std::numeric_limits<double>::quiet_NaN(),
                             std::numeric_limits<double>::infinity(),
                             -std::numeric_limits<double>::infinity()};
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::size_t> at(0, bad.size() - 1);
  std::size_t placed = 0;
  for (int i = 0; i < 300; ++i) {
    const std::size_t k = at(rng);
    if (std::isfinite(bad[k])) ++placed;
    bad[k] = specials[i % 3];
    gas[k] = 0.0;  // gas_value(0.5)
  }
  const auto m = extract(view(bad, d), {});
  EXPECT_EQ(m.non_finite_samples, placed);
  const auto t = check(m);
  EXPECT_TRUE(t.closed()) << t.str();
  // NaN/Inf mesh exactly as gas would.
  const auto g = extract(view(gas, d), {});
  EXPECT_EQ(m.vertices, g.vertices);
  EXPECT_EQ(m.triangles, g.triangles);
  EXPECT_EQ(m.normals, g.normals);
  EXPECT_EQ(g.non_finite_samples, 0u);
}

TEST(NonFinite, AllNaNIsEmptyAndCounted) {
  const std::array<int, 3> d{3, 3, 3};
  std::vector<float> v(27, std::numeric_limits<float>::quiet_NaN());
  const auto m = extract(view(v, d), {});
  EXPECT_TRUE(m.empty());
  EXPECT_EQ(m.non_finite_samples, 27u);
}

TEST(Constant, GasOrThresholdGivesNoMesh) {
  const std::array<int, 3> d{6, 7, 8};
  for (float c : {0.0f, 0.25f, 0.5f}) {
    std::vector<float> v(6 * 7 * 8, c);
    const auto m = extract(view(v, d), {});
    EXPECT_TRUE(m.empty()) << c;
    EXPECT_EQ(mesh2_sdl(m, "texture { T }"), "") << c;
  }
}

TEST(Constant, LiquidEverywhereIsClosedByTheWallsExactlyAtTheCellFaces) {
  const std::array<int, 3> d{6, 7, 8};
  const std::array<int, 3> first{11, -3, 2};
  std::vector<float> v(6 * 7 * 8, 1.0f);
  const auto m = extract(view(v, d, first), {});
  const auto t = check(m);
  EXPECT_TRUE(t.closed()) << t.str();
  EXPECT_EQ(t.euler, 2);
  for (int k = 0; k < 3; ++k) {
    double lo = 1e9, hi = -1e9;
    for (const auto& p : m.vertices) lo = std::min(lo, p[k]), hi = std::max(hi, p[k]);
    EXPECT_EQ(lo, first[k] - 1.0) << k;  // the domain's face: cell first_cell spans [first - 1, first]
    EXPECT_EQ(hi, first[k] - 1.0 + d[k]) << k;
  }
  // Without the gas outside there is no surface at all.
  ExtractOptions o;
  o.outside_is_gas = false;
  EXPECT_TRUE(extract(view(v, d, first), o).empty());
}

TEST(Droplet, SingleCellIsAnOctahedronAnywhere) {
  const std::array<int, 3> d{5, 4, 6};
  for (const auto& c : std::vector<std::array<int, 3>>{{2, 2, 3}, {0, 0, 0}, {4, 3, 5}, {0, 3, 2}}) {
    auto v = zeros(d);
    v[idx(d, c[0], c[1], c[2])] = 1.0f;
    const auto m = extract(view(v, d), {});
    const auto t = check(m);
    ASSERT_TRUE(t.closed()) << t.str();
    EXPECT_EQ(m.vertices.size(), 6u);
    EXPECT_EQ(m.triangles.size(), 8u);
    EXPECT_NEAR(t.volume, 1.0 / 6, 1e-12);  // vertices half a cell out along each axis
    for (std::size_t i = 0; i < m.vertices.size(); ++i) {
      const auto& p = m.vertices[i];
      const double r[3] = {p[0] - (c[0] + 0.5), p[1] - (c[1] + 0.5), p[2] - (c[2] + 0.5)};
      EXPECT_NEAR(std::abs(r[0]) + std::abs(r[1]) + std::abs(r[2]), 0.5, 1e-12);
      // The normal points away from the droplet's centre.
      EXPECT_GT(r[0] * m.normals[i][0] + r[1] * m.normals[i][1] + r[2] * m.normals[i][2], 0.49);
    }
  }
}

TEST(Sheet, OneCellThickSheetsAlongEachAxisAreClosedWithOutwardNormals) {
  const std::array<int, 3> d{9, 6, 7};
  for (int axis = 0; axis < 3; ++axis) {
    auto v = zeros(d);
    const int k = 2;
    for (int z = 0; z < d[2]; ++z)
      for (int y = 0; y < d[1]; ++y)
        for (int x = 0; x < d[0]; ++x)
          if ((axis == 0 ? x : axis == 1 ? y : z) == k) v[idx(d, x, y, z)] = 1.0f;
    const auto m = extract(view(v, d), {});
    const auto t = check(m);
    ASSERT_TRUE(t.closed()) << "axis " << axis << ": " << t.str();
    EXPECT_EQ(t.euler, 2);
    const double mid = k + 0.5;
    for (std::size_t i = 0; i < m.vertices.size(); ++i) {
      const double off = m.vertices[i][axis] - mid;
      if (std::abs(off) > 0.25) {  // on a face of the sheet (not on a rim across it)
        EXPECT_GT(m.normals[i][axis] * (off > 0 ? 1 : -1), 0.5) << "axis " << axis << " vertex " << i;
      }
    }
    // Thickness 1 over the domain's cross-section, less the chamfered rims.
    const double area = double(d[0]) * d[1] * d[2] / d[axis];
    EXPECT_LT(t.volume, area);
    EXPECT_GT(t.volume, 0.7 * area);
  }
}

TEST(Ambiguous, CheckerboardCellsStaySeparateDroplets) {
  // Every face of every cube is ambiguous; the gas stays connected, so each liquid cell is its own droplet.
  const std::array<int, 3> d{6, 5, 4};
  auto v = zeros(d);
  int cells = 0;
  for (int z = 0; z < d[2]; ++z)
    for (int y = 0; y < d[1]; ++y)
      for (int x = 0; x < d[0]; ++x)
        if ((x + y + z) % 2 == 0) v[idx(d, x, y, z)] = 1.0f, ++cells;
  const auto m = extract(view(v, d), {});
  const auto t = check(m);
  EXPECT_TRUE(t.closed()) << t.str();
  EXPECT_EQ(t.euler, 2 * cells);
  EXPECT_EQ(m.vertices.size(), 6u * cells);
  EXPECT_NEAR(t.volume, cells / 6.0, 1e-9);
}

TEST(Ambiguous, GasCheckerboardInLiquidIsClosed) {
  const std::array<int, 3> d{6, 5, 4};
  std::vector<float> v(6 * 5 * 4, 1.0f);
  for (int z = 0; z < d[2]; ++z)
    for (int y = 0; y < d[1]; ++y)
      for (int x = 0; x < d[0]; ++x)
        if ((x + y + z) % 2 == 0) v[idx(d, x, y, z)] = 0.0f;
  const auto t = check(extract(view(v, d), {}));
  EXPECT_TRUE(t.closed()) << t.str();
  EXPECT_GT(t.volume, 0);
}

TEST(Dims, NonCubicAndOffsetVolumesShiftExactly) {
  const std::array<int, 3> d{13, 5, 7};
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(0, 1);
  auto v = zeros(d);
  for (auto& x : v) x = u(rng);
  const auto a = extract(view(v, d), {});
  const auto b = extract(view(v, d, {101, -7, 33}), {});
  EXPECT_TRUE(check(a).closed());
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_EQ(a.normals, b.normals);
  for (std::size_t i = 0; i < a.vertices.size(); ++i) {
    EXPECT_NEAR(b.vertices[i][0] - a.vertices[i][0], 100, 1e-9);
    EXPECT_NEAR(b.vertices[i][1] - a.vertices[i][1], -8, 1e-9);
    EXPECT_NEAR(b.vertices[i][2] - a.vertices[i][2], 32, 1e-9);
  }
  for (const auto& p : a.vertices)
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(p[k], 0);
      EXPECT_LE(p[k], d[k]);
    }
}

TEST(Dims, ThinVolumes) {
  for (const auto& d :
       std::vector<std::array<int, 3>>{{1, 1, 1}, {1, 7, 1}, {70, 1, 2}, {1, 1, 130}, {65, 3, 2}}) {
    std::vector<float> v(std::size_t(d[0]) * d[1] * d[2], 1.0f);
    const auto t = check(extract(view(v, d), {}));
    EXPECT_TRUE(t.closed()) << d[0] << "x" << d[1] << "x" << d[2] << ": " << t.str();
    EXPECT_EQ(t.euler, 2);
  }
}

TEST(Threads, TheMeshIsBitwiseTheSameForAnyThreadCount) {
  const std::array<int, 3> d{40, 33, 47};
  const auto fill = test::sphere_fill(d, {20, 17, 21}, 14);
  std::vector<float> wavy(fill.size());
  for (std::size_t i = 0; i < wavy.size(); ++i) wavy[i] = float(std::sin(0.7 * i) * 0.5 + 0.5);
  ExtractOptions o;
  const auto a = extract(view(fill, d), o);
  const auto w = extract(view(wavy, d), o);
  for (int threads : {2, 3, 4, 7, 0}) {
    o.threads = threads;
    const auto b = extract(view(fill, d), o);
    EXPECT_EQ(a.vertices, b.vertices) << threads;
    EXPECT_EQ(a.normals, b.normals) << threads;
    EXPECT_EQ(a.triangles, b.triangles) << threads;
    const auto x = extract(view(wavy, d), o);
    EXPECT_EQ(w.vertices, x.vertices) << threads;
    EXPECT_EQ(w.normals, x.normals) << threads;
    EXPECT_EQ(w.triangles, x.triangles) << threads;
  }
}

TEST(Types, FloatAndDoubleGiveTheSameMeshForTheSameValues) {
  const std::array<int, 3> d{16, 12, 10};
  const auto fill = test::sphere_fill(d, {8, 6, 5}, 4.3);
  std::vector<float> f(fill.begin(), fill.end());
  std::vector<double> g(f.begin(), f.end());
  const auto a = extract(view(f, d), {}), b = extract(view(g, d), {});
  EXPECT_EQ(a.vertices, b.vertices);
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_EQ(a.normals, b.normals);
}

TEST(Walls, LiquidTouchingTheWallsIsClosed) {
  // A sphere cut by five of the six domain faces.
  const std::array<int, 3> d{12, 12, 12};
  const auto fill = test::sphere_fill(d, {6, 6, 3}, 7.5);
  const auto m = extract(view(fill, d), {});
  const auto t = check(m);
  EXPECT_TRUE(t.closed()) << t.str();
  EXPECT_EQ(t.euler, 2);
  // Without the gas layer the cut stays open.
  ExtractOptions o;
  o.outside_is_gas = false;
  const auto open = check(extract(view(fill, d), o));
  EXPECT_GT(open.boundary_edges, 0u);
  EXPECT_EQ(open.non_manifold_edges, 0u);
  EXPECT_EQ(open.misoriented_edges, 0u);
}

TEST(Walls, AwayFromTheWallsTheGasLayerChangesNothing) {
  const std::array<int, 3> d{14, 14, 14};
  const auto fill = test::sphere_fill(d, {7, 7, 7}, 4);
  ExtractOptions o;
  const auto a = extract(view(fill, d), o);
  o.outside_is_gas = false;
  const auto b = extract(view(fill, d), o);
  EXPECT_EQ(a.vertices, b.vertices);
  EXPECT_EQ(a.triangles, b.triangles);
}

TEST(Errors, BadInputIsRejectedWithTheCause) {
  std::vector<float> v(8, 1.0f);
  auto expect_error = [](auto&& f, const std::string& part) {
    try {
      f();
      ADD_FAILURE() << "no error for " << part;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  expect_error([&] { extract(view(v, {2, 2, 0}), {}); }, "dims");
  expect_error([&] { extract(view(v, {-1, 2, 2}), {}); }, "dims");
  expect_error([&] { extract(VolumeView<float>{nullptr, {2, 2, 2}, {1, 1, 1}}, {}); }, "no values");
  ExtractOptions o;
  o.iso = std::nan("");
  expect_error([&] { extract(view(v, {2, 2, 2}), o); }, "iso");
  o = {};
  o.normals = NormalSource::Given;
  expect_error([&] { extract(view(v, {2, 2, 2}), o); }, "given_normals");
  o = {};
  o.threads = -1;
  expect_error([&] { extract(view(v, {2, 2, 2}), o); }, "threads");
}

}  // namespace
}  // namespace povstream::mesh
