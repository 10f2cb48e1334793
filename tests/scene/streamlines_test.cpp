// The streamline integrator against flows whose lines are known: a solid-body rotation (a linear field, so
// trilinear interpolation is exact and only RK4's error is left: its observed order must be 4), Poiseuille
// flow (straight lines ending on the box's faces), a block in a uniform flow (Wall), flows into a zero of
// the field (Stagnation), the two directions, thread counts, and inputs that must not break it.
#include "povstream/scene/streamlines.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>

namespace povstream::scene {
namespace {

using Vec = std::array<double, 3>;
using Field = std::function<Vec(const Vec&)>;
constexpr double kPi = 3.14159265358979323846;

VectorGrid sample(std::array<int, 3> n, Vec origin, double spacing, const Field& f) {
  VectorGrid g;
  g.n = n, g.origin = origin, g.spacing = spacing;
  g.values.resize(3 * static_cast<std::size_t>(n[0]) * n[1] * n[2]);
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const Vec u = f({origin[0] + spacing * i, origin[1] + spacing * j, origin[2] + spacing * k});
        for (int c = 0; c < 3; ++c) g.values[3 * (i + n[0] * (j + n[1] * k)) + c] = u[c];
      }
  return g;
}

void set_sample(VectorGrid& g, int i, int j, int k, Vec u) {
  for (int c = 0; c < 3; ++c) g.values[3 * (i + g.n[0] * (j + g.n[1] * k)) + c] = u[c];
}

double distance(const Vec& a, const Vec& b) {
  return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
}

// Whether the sample nearest to p (what the integrator calls a wall) is solid.
bool nearest_solid(const VectorGrid& g, const Vec& p) {
  int s[3];
  for (int a = 0; a < 3; ++a) {
    const double x = std::clamp((p[a] - g.origin[a]) / g.spacing, 0.0, g.n[a] - 1.0);
    s[a] = static_cast<int>(std::floor(x + 0.5));
  }
  return g.solid(s[0], s[1], s[2]);
}

void expect_finite(const Streamline& line) {
  ASSERT_EQ(line.points.size(), line.speed.size());
  for (std::size_t i = 0; i < line.points.size(); ++i) {
    for (double c : line.points[i]) ASSERT_TRUE(std::isfinite(c)) << "point " << i;
    ASSERT_TRUE(std::isfinite(line.speed[i])) << "speed " << i;
    ASSERT_GE(line.speed[i], 0);
  }
  if (!line.points.empty()) {
    ASSERT_LT(line.seed_index, line.points.size());
  }
}

Streamline one(const VectorGrid& g, const Vec& seed, const StreamlineOptions& o) {
  auto lines = integrate_streamlines(g, {seed}, o);
  EXPECT_EQ(lines.size(), 1u);
  return lines.empty() ? Streamline{} : lines.front();
}

// ---------------------------------------------------------------------------------------------------------
// 1. Solid-body rotation: u = omega e_z x (x - c) on a 41 x 41 x 1 grid, one revolution at radius 12.

struct RotationErrors {
  double radius = 0;   // max over the points of | |x - c| - R |
  double closing = 0;  // |end - seed| after one revolution
  StreamStop stop = StreamStop::Box;
  std::size_t points = 0;
};

RotationErrors rotate(double spacing, const Vec& origin, double h, double omega) {
  const int n = 41;
  const Vec c{origin[0] + spacing * (n - 1) / 2, origin[1] + spacing * (n - 1) / 2, origin[2]};
  const VectorGrid g = sample({n, n, 1}, origin, spacing, [&](const Vec& x) -> Vec {
    return {-omega * (x[1] - c[1]), omega * (x[0] - c[0]), 0};
  });
  const double R = 12;
  const Vec seed{c[0] + R, c[1], c[2]};
  StreamlineOptions o;
  o.step = h;
  o.max_length = 2 * kPi * R;
  o.direction = StreamDirection::Forward;
  const Streamline line = one(g, seed, o);
  RotationErrors e;
  e.stop = line.forward_stop;
  e.points = line.points.size();
  for (const Vec& p : line.points) {
    EXPECT_EQ(p[2], c[2]);  // the line stays in the grid's plane
    e.radius = std::max(e.radius, std::abs(std::hypot(p[0] - c[0], p[1] - c[1]) - R));
  }
  if (!line.points.empty()) e.closing = distance(line.points.back(), seed);
  return e;
}

void expect_fourth_order(double spacing, const Vec& origin, double omega, const std::string& label) {
  const double steps[] = {1, 0.5, 0.25, 0.125};
  RotationErrors e[4];
  for (int s = 0; s < 4; ++s) {
    e[s] = rotate(spacing, origin, steps[s], omega);
    EXPECT_EQ(e[s].stop, StreamStop::Length) << label << " h=" << steps[s];
    // One revolution is 2 pi R / h steps, the last one shorter; plus the seed.
    EXPECT_EQ(e[s].points, static_cast<std::size_t>(std::ceil(2 * kPi * 12 / steps[s])) + 1);
    std::printf("[rotation %s] h=%-5g radius error %.3e  closing error %.3e", label.c_str(), steps[s],
                e[s].radius, e[s].closing);
    if (s > 0)
      std::printf("  order radius %.2f closing %.2f", std::log2(e[s - 1].radius / e[s].radius),
                  std::log2(e[s - 1].closing / e[s].closing));
    std::printf("\n");
  }
  ::testing::Test::RecordProperty(label + "_radius_error_h1", std::to_string(e[0].radius));
  ::testing::Test::RecordProperty(label + "_closing_error_h1", std::to_string(e[0].closing));
  // The closing error is RK4's global error (the phase along the circle): order 4. The radius error is one
  // order better: on a circle the radial part of RK4's local error is O(h^6), not O(h^5) (as for the
  // linear rotation, whose RK4 amplification is 1 - theta^6 / 144 + ...), so it accumulates to O(h^5).
  for (int s = 1; s < 4; ++s) {
    for (auto [name, coarse, fine, expected] : {std::tuple{"closing", e[s - 1].closing, e[s].closing, 4.0},
                                                std::tuple{"radius", e[s - 1].radius, e[s].radius, 5.0}}) {
      if (fine < 1e-12) continue;  // rounding, not truncation, from here on
      const double order = std::log2(coarse / fine);
      EXPECT_NEAR(order, expected, 0.5) << label << " " << name << " error, h=" << steps[s - 1] << " -> "
                                        << steps[s];
      ::testing::Test::RecordProperty(label + "_" + name + "_order_h" + std::to_string(s), std::to_string(order));
    }
  }
  // A real error, not a line that went nowhere: the coarsest step is visibly off the circle.
  EXPECT_GT(e[0].closing, 1e-9);
  EXPECT_LT(e[0].radius, 1e-3);
}

TEST(Streamlines, SolidBodyRotationIsFourthOrder) {
  expect_fourth_order(1, {0, 0, 0}, 1, "spacing1");
}

TEST(Streamlines, SolidBodyRotationIsFourthOrderWithStrideAndOrigin) {
  // Stride 2 and an origin off 0: the same circle in cells, the field sampled half as densely; the
  // rotation rate does not matter (the integrator follows the direction, not the speed).
  expect_fourth_order(2, {-17.5, 3.25, 0.5}, 0.03, "spacing2");
}

TEST(Streamlines, InterpolationIsExactOnALinearField) {
  const auto f = [](const Vec& x) -> Vec {
    return {1 + 2 * x[0] - x[1] + 0.5 * x[2], -3 + x[1], 0.25 * x[0] + x[1] - 2 * x[2] + 7};
  };
  const VectorGrid g = sample({5, 6, 7}, {1.5, -2, 0.5}, 1.5, f);
  for (const Vec& p : {Vec{1.5, -2, 0.5}, Vec{3.1, 0.7, 4.4}, Vec{7.5, 5.5, 9.5}, Vec{4.99, 1.01, 2.2}}) {
    const Vec u = interpolate(g, p), want = f(p);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(u[c], want[c], 1e-12) << c;
  }
  // Clamped to the box: outside it the field is the face's.
  const Vec outside = interpolate(g, {-100, 0.7, 4.4}), face = interpolate(g, {1.5, 0.7, 4.4});
  for (int c = 0; c < 3; ++c) EXPECT_EQ(outside[c], face[c]);
  const Vec nan = interpolate(g, {std::nan(""), 0, 0});
  for (double c : nan) EXPECT_EQ(c, 0);
}

// ---------------------------------------------------------------------------------------------------------
// 2. Poiseuille flow along y: every line is straight and ends on the faces y = lo and y = hi.

TEST(Streamlines, PoiseuilleLinesAreStraightAndEndOnTheFaces) {
  const Vec origin{0.5, 0.5, 0.5};
  const std::array<int, 3> n{21, 31, 5};
  const double xc = 10.5, a = 11, U = 0.05;
  const VectorGrid g = sample(n, origin, 1, [&](const Vec& x) -> Vec {
    const double r = (x[0] - xc) / a;
    return {0, U * (1 - r * r), 0};
  });
  const double y_lo = origin[1], y_hi = origin[1] + (n[1] - 1);
  std::vector<Vec> seeds;
  for (double x : {0.5, 1.3, 4.7, 10.5, 17.2, 20.5})
    for (double z : {0.5, 2.25, 4.5}) seeds.push_back({x, 10.3, z});
  StreamlineOptions o;
  o.step = 0.5;
  const auto lines = integrate_streamlines(g, seeds, o);
  ASSERT_EQ(lines.size(), seeds.size());
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const Streamline& l = lines[i];
    SCOPED_TRACE("seed " + std::to_string(i));
    expect_finite(l);
    ASSERT_GT(l.points.size(), 40u);
    EXPECT_EQ(l.points[l.seed_index], seeds[i]);
    for (std::size_t p = 0; p < l.points.size(); ++p) {
      EXPECT_NEAR(l.points[p][0], seeds[i][0], 1e-12);
      EXPECT_NEAR(l.points[p][2], seeds[i][2], 1e-12);
      if (p > 0) {
        EXPECT_GT(l.points[p][1], l.points[p - 1][1]);  // the y extent grows along the line
      }
      // Linear in x between samples: below the parabola by spacing^2 t (1 - t) |u''| / 2 <= U / (4 a^2).
      const double r = (seeds[i][0] - xc) / a;
      EXPECT_LE(l.speed[p], U * (1 - r * r) + 1e-15);
      EXPECT_GE(l.speed[p], U * (1 - r * r) - U / (4 * a * a) - 1e-15);
    }
    EXPECT_EQ(l.backward_stop, StreamStop::Box);
    EXPECT_EQ(l.forward_stop, StreamStop::Box);
    EXPECT_NEAR(l.points.front()[1], y_lo, 1e-9);
    EXPECT_NEAR(l.points.back()[1], y_hi, 1e-9);
  }
}

// ---------------------------------------------------------------------------------------------------------
// 3. Walls: a block of solid samples in a uniform flow.

VectorGrid flow_with_block() {
  VectorGrid g = sample({40, 11, 3}, {0, 0, 0}, 1, [](const Vec&) -> Vec { return {1, 0, 0}; });
  for (int k = 0; k < 3; ++k)
    for (int j = 3; j <= 7; ++j)
      for (int i = 20; i <= 24; ++i) set_sample(g, i, j, k, {0, 0, 0});
  return g;
}

TEST(Streamlines, ALineAimedAtAWallEndsBeforeIt) {
  const VectorGrid g = flow_with_block();
  StreamlineOptions o;
  o.step = 0.7;
  for (double y : {5.0, 3.2, 7.4}) {
    SCOPED_TRACE("y=" + std::to_string(y));
    const Streamline l = one(g, {4.1, y, 1}, o);
    expect_finite(l);
    EXPECT_EQ(l.forward_stop, StreamStop::Wall);
    EXPECT_EQ(l.backward_stop, StreamStop::Box);
    EXPECT_EQ(l.points.front()[0], 0);  // on the face x = 0
    for (const Vec& p : l.points) EXPECT_FALSE(nearest_solid(g, p)) << p[0];
    // The block's samples start at x = 20: its nearest-sample region at 19.5.
    EXPECT_LT(l.points.back()[0], 19.5);
    EXPECT_GT(l.points.back()[0], 19.5 - 1e-5);
    EXPECT_NEAR(l.points.back()[1], y, 1e-12);
  }
}

TEST(Streamlines, ALineBesideAWallPasses) {
  const VectorGrid g = flow_with_block();
  for (double y : {9.0, 7.6, 2.4, 0.0}) {
    const Streamline l = one(g, {4.1, y, 1}, StreamlineOptions{});
    expect_finite(l);
    EXPECT_EQ(l.forward_stop, StreamStop::Box) << y;
    EXPECT_EQ(l.points.back()[0], 39) << y;
    for (const Vec& p : l.points) EXPECT_NEAR(p[1], y, 1e-12);
  }
}

TEST(Streamlines, ASeedInAWallHasNoPoints) {
  const VectorGrid g = flow_with_block();
  // 19.6 rounds to sample 20, inside the block; 19.4 to sample 19, outside.
  const auto lines = integrate_streamlines(g, {{22, 5, 1}, {19.6, 5, 1}, {19.4, 5, 1}}, StreamlineOptions{});
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_TRUE(lines[0].points.empty());
  EXPECT_TRUE(lines[1].points.empty());
  ASSERT_FALSE(lines[2].points.empty());
  EXPECT_EQ(lines[2].forward_stop, StreamStop::Wall);
  EXPECT_EQ(lines[2].points.size(), lines[2].seed_index + 2);  // one shortened step, to 19.5
}

TEST(Streamlines, ACurvedLineStopsAtAWallItMeetsSideways) {
  // An outward spiral around (20, 20) inside a solid ring of samples at radius 10: the line meets the
  // ring at a glancing angle, not head-on.
  VectorGrid g = sample({41, 41, 1}, {0, 0, 0}, 1, [](const Vec& x) -> Vec {
    return {-(x[1] - 20) + 0.3 * (x[0] - 20), (x[0] - 20) + 0.3 * (x[1] - 20), 0};  // outward spiral
  });
  for (int j = 0; j < 41; ++j)
    for (int i = 0; i < 41; ++i)
      if (std::abs(std::hypot(i - 20.0, j - 20.0) - 10) < 0.75) set_sample(g, i, j, 0, {0, 0, 0});
  StreamlineOptions o;
  o.step = 0.25;
  o.direction = StreamDirection::Forward;
  const Streamline l = one(g, {24, 20, 0}, o);
  expect_finite(l);
  EXPECT_EQ(l.forward_stop, StreamStop::Wall);
  for (const Vec& p : l.points) EXPECT_FALSE(nearest_solid(g, p));
  EXPECT_GT(std::hypot(l.points.back()[0] - 20, l.points.back()[1] - 20), 8);
}

// ---------------------------------------------------------------------------------------------------------
// 4. Stagnation.

TEST(Streamlines, ALineIntoADecayingFieldStopsAtTheStopSpeed) {
  // u = (x0 - x, 0, 0): |u| = stop_speed at x0 - stop_speed.
  const double x0 = 20.5;
  const VectorGrid g = sample({41, 5, 1}, {0, 0, 0}, 1, [&](const Vec& x) -> Vec { return {x0 - x[0], 0, 0}; });
  StreamlineOptions o;
  o.stop_speed = 0.5;
  const Streamline l = one(g, {5, 2, 0}, o);
  expect_finite(l);
  EXPECT_EQ(l.forward_stop, StreamStop::Stagnation);
  EXPECT_NEAR(l.points.back()[0], x0 - 0.5, 1e-5);
  EXPECT_LT(l.points.back()[0], x0 - 0.5);
  EXPECT_GT(l.speed.back(), 0.5);
  for (double s : l.speed) EXPECT_GT(s, 0.5);
  // Backward the flow comes from the face x = 0.
  EXPECT_EQ(l.backward_stop, StreamStop::Box);
  EXPECT_EQ(l.points.front()[0], 0);
}

TEST(Streamlines, WithStopSpeedZeroALineStopsAtAnExactZero) {
  // The zero lies between two samples (a sample whose components are all 0 is solid: a wall).
  const double x0 = 20.5;
  const VectorGrid g = sample({41, 5, 1}, {0, 0, 0}, 1, [&](const Vec& x) -> Vec { return {x0 - x[0], 0, 0}; });
  StreamlineOptions o;
  o.stop_speed = 0;
  o.direction = StreamDirection::Forward;
  // From 10.5 a stage lands on 20.5 itself (speed exactly 0); from 10.3 the field turns round within a
  // step: both stop there, neither oscillates about the zero until max_length.
  for (double x : {10.5, 10.3}) {
    const Streamline l = one(g, {x, 2, 0}, o);
    expect_finite(l);
    EXPECT_EQ(l.forward_stop, StreamStop::Stagnation) << x;
    EXPECT_NEAR(l.points.back()[0], x0, 1e-5) << x;
    EXPECT_LT(l.points.size(), 30u) << x;
  }
  // The same field with its zero on a sample: that sample is solid, the line ends at the Wall before it.
  const VectorGrid on_sample =
      sample({41, 5, 1}, {0, 0, 0}, 1, [](const Vec& x) -> Vec { return {20 - x[0], 0, 0}; });
  const Streamline w = one(on_sample, {10.3, 2, 0}, o);
  EXPECT_EQ(w.forward_stop, StreamStop::Wall);
  EXPECT_NEAR(w.points.back()[0], 19.5, 1e-5);
}

TEST(Streamlines, AStagnationPointFlowStopsNearItsCentre) {
  // u = (x - xc, -(y - yc), 0) with its centre between samples; a seed on the inflow axis.
  const double xc = 15.5, yc = 15.5;
  const VectorGrid g = sample({32, 32, 1}, {0, 0, 0}, 1,
                              [&](const Vec& x) -> Vec { return {x[0] - xc, -(x[1] - yc), 0}; });
  StreamlineOptions o;
  o.stop_speed = 0.25;
  const Streamline l = one(g, {xc, yc + 8, 0}, o);
  expect_finite(l);
  EXPECT_EQ(l.forward_stop, StreamStop::Stagnation);
  EXPECT_NEAR(l.points.back()[1], yc + 0.25, 1e-5);
  EXPECT_EQ(l.backward_stop, StreamStop::Box);
  EXPECT_EQ(l.points.front()[1], 31);
  for (const Vec& p : l.points) EXPECT_NEAR(p[0], xc, 1e-12);
}

// ---------------------------------------------------------------------------------------------------------
// 5. Directions.

TEST(Streamlines, DirectionsGiveTheirHalves) {
  const VectorGrid g = sample({21, 5, 1}, {0, 0, 0}, 1, [](const Vec&) -> Vec { return {2, 0, 0}; });
  StreamlineOptions o;
  o.step = 0.5;
  o.max_length = 3;
  const Vec seed{10.25, 2, 0};
  o.direction = StreamDirection::Forward;
  const Streamline f = one(g, seed, o);
  o.direction = StreamDirection::Backward;
  const Streamline b = one(g, seed, o);
  o.direction = StreamDirection::Both;
  const Streamline both = one(g, seed, o);

  ASSERT_EQ(f.points.size(), 7u);
  EXPECT_EQ(f.seed_index, 0u);
  ASSERT_EQ(b.points.size(), 7u);
  EXPECT_EQ(b.seed_index, 6u);
  ASSERT_EQ(both.points.size(), 13u);
  EXPECT_EQ(both.seed_index, 6u);
  for (const Streamline* l : {&f, &b, &both}) {
    EXPECT_EQ(l->points[l->seed_index], seed);
    EXPECT_EQ(l->backward_stop, StreamStop::Length);
    EXPECT_EQ(l->forward_stop, StreamStop::Length);
    for (double s : l->speed) EXPECT_DOUBLE_EQ(s, 2);
  }
  for (std::size_t i = 0; i < 7; ++i) {
    EXPECT_NEAR(f.points[i][0], 10.25 + 0.5 * i, 1e-12);
    EXPECT_NEAR(b.points[i][0], 7.25 + 0.5 * i, 1e-12);
    EXPECT_EQ(both.points[i], b.points[i]);
    EXPECT_EQ(both.points[6 + i], f.points[i]);
  }
  // The last step of a direction is shortened to end at max_length exactly.
  o.max_length = 2.2;
  const Streamline short_line = one(g, seed, o);
  EXPECT_NEAR(short_line.points.back()[0], 12.45, 1e-12);
  EXPECT_NEAR(short_line.points.front()[0], 8.05, 1e-12);
  EXPECT_EQ(short_line.points.size(), 11u);
}

// ---------------------------------------------------------------------------------------------------------
// 6. Determinism across thread counts.

TEST(Streamlines, ThreadCountsGiveTheSameBytes) {
  VectorGrid g = sample({24, 20, 16}, {0.5, 0.5, 0.5}, 1, [](const Vec& x) -> Vec {
    return {std::sin(0.3 * x[1]) + 0.2, std::cos(0.25 * x[2]) * std::sin(0.2 * x[0]), 0.3 * std::cos(0.2 * x[1])};
  });
  for (int k = 6; k < 10; ++k)
    for (int j = 8; j < 12; ++j)
      for (int i = 10; i < 14; ++i) set_sample(g, i, j, k, {0, 0, 0});
  std::vector<Vec> seeds;
  for (int s = 0; s < 60; ++s) seeds.push_back({1 + (s * 7) % 22 + 0.37, 1 + (s * 5) % 18 + 0.11, 1 + (s * 3) % 14 + 0.5});
  StreamlineOptions o;
  o.step = 0.3;
  o.max_length = 80;
  const auto serial = integrate_streamlines(g, seeds, o, 1);
  for (int threads : {2, 3, 64}) {
    const auto parallel = integrate_streamlines(g, seeds, o, threads);
    ASSERT_EQ(parallel.size(), serial.size());
    for (std::size_t i = 0; i < serial.size(); ++i) {
      const Streamline &a = serial[i], &b = parallel[i];
      ASSERT_EQ(a.points.size(), b.points.size()) << i;
      ASSERT_EQ(a.seed_index, b.seed_index);
      ASSERT_EQ(a.backward_stop, b.backward_stop);
      ASSERT_EQ(a.forward_stop, b.forward_stop);
      EXPECT_EQ(0, std::memcmp(a.points.data(), b.points.data(), a.points.size() * sizeof(Vec))) << i;
      EXPECT_EQ(0, std::memcmp(a.speed.data(), b.speed.data(), a.speed.size() * sizeof(double))) << i;
    }
  }
  std::size_t points = 0;
  for (const auto& l : serial) points += l.points.size();
  EXPECT_GT(points, 1000u);  // the lines went somewhere
}

// ---------------------------------------------------------------------------------------------------------
// 7. Hard cases.

TEST(Streamlines, NonFiniteSamplesAreWalls) {
  VectorGrid g = sample({30, 9, 1}, {0, 0, 0}, 1, [](const Vec&) -> Vec { return {1, 0.1, 0}; });
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  set_sample(g, 15, 4, 0, {nan, 0, 0});
  set_sample(g, 10, 2, 0, {1, inf, 0});
  set_sample(g, 20, 6, 0, {-inf, nan, 1});
  EXPECT_TRUE(g.solid(15, 4, 0));
  EXPECT_TRUE(g.solid(10, 2, 0));
  EXPECT_FALSE(g.solid(11, 2, 0));
  for (double c : interpolate(g, {15.2, 4.1, 0})) EXPECT_TRUE(std::isfinite(c));
  std::vector<Vec> seeds;
  for (int s = 0; s < 40; ++s) seeds.push_back({0.25 * s, 0.2 * s, 0});
  const auto lines = integrate_streamlines(g, seeds, StreamlineOptions{});
  int walls = 0;
  for (const auto& l : lines) {
    expect_finite(l);
    for (const Vec& p : l.points) EXPECT_FALSE(nearest_solid(g, p));
    walls += (l.forward_stop == StreamStop::Wall) + (l.backward_stop == StreamStop::Wall);
  }
  EXPECT_GT(walls, 0);
}

TEST(Streamlines, AZeroFieldIsAllWall) {
  const VectorGrid g = sample({8, 8, 8}, {0, 0, 0}, 1, [](const Vec&) -> Vec { return {0, 0, 0}; });
  const auto lines = integrate_streamlines(g, {{3, 3, 3}, {0, 0, 0}}, StreamlineOptions{}, 2);
  ASSERT_EQ(lines.size(), 2u);
  for (const auto& l : lines) EXPECT_TRUE(l.points.empty());
}

TEST(Streamlines, EmptyGridsAndNoSeeds) {
  VectorGrid empty;
  const auto lines = integrate_streamlines(empty, {{0, 0, 0}, {1, 2, 3}}, StreamlineOptions{}, 4);
  ASSERT_EQ(lines.size(), 2u);
  for (const auto& l : lines) EXPECT_TRUE(l.points.empty());
  for (double c : interpolate(empty, {0, 0, 0})) EXPECT_EQ(c, 0);
  const VectorGrid g = sample({4, 4, 4}, {0, 0, 0}, 1, [](const Vec&) -> Vec { return {1, 0, 0}; });
  EXPECT_TRUE(integrate_streamlines(g, {}, StreamlineOptions{}, 8).empty());
}

TEST(Streamlines, OneSampleAxesKeepTheLineInTheirPlane) {
  // 1 x 1 x 12: a line along z; the x and y components (which would leave the line) are dropped.
  const VectorGrid column = sample({1, 1, 12}, {3.5, 4.5, 0.5}, 1, [](const Vec&) -> Vec { return {0.3, -2, 1}; });
  const Streamline l = one(column, {3.5, 4.5, 6}, StreamlineOptions{});
  expect_finite(l);
  EXPECT_EQ(l.backward_stop, StreamStop::Box);
  EXPECT_EQ(l.forward_stop, StreamStop::Box);
  EXPECT_EQ(l.points.front()[2], 0.5);
  EXPECT_EQ(l.points.back()[2], 11.5);
  for (const Vec& p : l.points) {
    EXPECT_EQ(p[0], 3.5);
    EXPECT_EQ(p[1], 4.5);
  }
  for (double s : l.speed) EXPECT_DOUBLE_EQ(s, 1);
  // A seed off the plane is outside the box.
  EXPECT_TRUE(one(column, {3.6, 4.5, 6}, StreamlineOptions{}).points.empty());
  // 1 x 1 x 1: the box is a point; the field left there is 0 along every axis: Stagnation.
  const VectorGrid point = sample({1, 1, 1}, {1, 1, 1}, 1, [](const Vec&) -> Vec { return {1, 1, 1}; });
  const Streamline p = one(point, {1, 1, 1}, StreamlineOptions{});
  ASSERT_EQ(p.points.size(), 1u);
  EXPECT_EQ(p.forward_stop, StreamStop::Stagnation);
  EXPECT_EQ(p.backward_stop, StreamStop::Stagnation);
  EXPECT_EQ(p.speed[0], 0);
}

TEST(Streamlines, SeedsOutsideTheBoxOrOnItsFace) {
  const VectorGrid g = sample({10, 10, 10}, {0.5, 0.5, 0.5}, 1, [](const Vec&) -> Vec { return {1, 0, 0}; });
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto lines = integrate_streamlines(
      g, {{0.4, 5, 5}, {5, 5, 10.6}, {nan, 5, 5}, {9.5, 5, 5}, {0.5, 5, 5}, {5, 0.5, 9.5}}, StreamlineOptions{});
  ASSERT_EQ(lines.size(), 6u);
  EXPECT_TRUE(lines[0].points.empty());
  EXPECT_TRUE(lines[1].points.empty());
  EXPECT_TRUE(lines[2].points.empty());
  // On the outflow face: nothing forward, the whole box backward.
  const Streamline& out = lines[3];
  EXPECT_EQ(out.forward_stop, StreamStop::Box);
  EXPECT_EQ(out.seed_index + 1, out.points.size());
  EXPECT_EQ(out.backward_stop, StreamStop::Box);
  EXPECT_EQ(out.points.front()[0], 0.5);
  // On the inflow face: the mirror image.
  const Streamline& in = lines[4];
  EXPECT_EQ(in.seed_index, 0u);
  EXPECT_EQ(in.backward_stop, StreamStop::Box);
  EXPECT_EQ(in.points.back()[0], 9.5);
  // On an edge, moving along it.
  const Streamline& edge = lines[5];
  EXPECT_EQ(edge.points.back(), (Vec{9.5, 0.5, 9.5}));
  for (const auto& l : lines) expect_finite(l);
}

TEST(Streamlines, MaxLengthZeroGivesTheSeedAlone) {
  const VectorGrid g = sample({10, 10, 1}, {0, 0, 0}, 1, [](const Vec&) -> Vec { return {1, 1, 0}; });
  StreamlineOptions o;
  o.max_length = 0;
  const Streamline l = one(g, {4, 4, 0}, o);
  ASSERT_EQ(l.points.size(), 1u);
  EXPECT_EQ(l.seed_index, 0u);
  EXPECT_EQ(l.forward_stop, StreamStop::Length);
  EXPECT_EQ(l.backward_stop, StreamStop::Length);
  EXPECT_DOUBLE_EQ(l.speed[0], std::sqrt(2.0));
}

TEST(Streamlines, HugeAndTinyVelocitiesNeitherOverflowNorVanish) {
  for (double scale : {1e300, 1e-300}) {
    const VectorGrid g = sample({10, 10, 1}, {0, 0, 0}, 1, [&](const Vec& x) -> Vec {
      return {scale * (x[1] - 4.5 + 0.1), -scale * (x[0] - 4.5), 0};
    });
    const Streamline l = one(g, {7, 4.5, 0}, StreamlineOptions{});
    expect_finite(l);
    EXPECT_EQ(l.forward_stop, StreamStop::Length) << scale;
    EXPECT_GT(l.points.size(), 3000u) << scale;
  }
}

TEST(Streamlines, InvalidInputsThrow) {
  const VectorGrid g = sample({4, 4, 4}, {0, 0, 0}, 1, [](const Vec&) -> Vec { return {1, 0, 0}; });
  StreamlineOptions o;
  for (double step : {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    o.step = step;
    EXPECT_THROW(integrate_streamlines(g, {{1, 1, 1}}, o), std::invalid_argument) << step;
  }
  o = StreamlineOptions{};
  o.max_length = std::numeric_limits<double>::infinity();
  EXPECT_THROW(integrate_streamlines(g, {{1, 1, 1}}, o), std::invalid_argument);
  o = StreamlineOptions{};
  o.stop_speed = -1;
  EXPECT_THROW(integrate_streamlines(g, {{1, 1, 1}}, o), std::invalid_argument);
  VectorGrid short_values = g;
  short_values.values.pop_back();
  EXPECT_THROW(integrate_streamlines(short_values, {{1, 1, 1}}, StreamlineOptions{}), std::invalid_argument);
  EXPECT_THROW(interpolate(short_values, {1, 1, 1}), std::invalid_argument);
  VectorGrid no_spacing = g;
  no_spacing.spacing = 0;
  EXPECT_THROW(integrate_streamlines(no_spacing, {{1, 1, 1}}, StreamlineOptions{}), std::invalid_argument);
}

TEST(Streamlines, StopNames) {
  EXPECT_STREQ(stop_name(StreamStop::Box), "box");
  EXPECT_STREQ(stop_name(StreamStop::Wall), "wall");
  EXPECT_STREQ(stop_name(StreamStop::Stagnation), "stagnation");
  EXPECT_STREQ(stop_name(StreamStop::Length), "length");
}

}  // namespace
}  // namespace povstream::scene
