// The VectorField's streamline integrator (scene/streamlines.hpp): speed against error.
//
// A 64^3 grid of a solid-body rotation about the z axis through the box's centre (a linear field:
// trilinear interpolation is exact, so the error is RK4's alone); 256 seeds at radii 6..26 on planes
// across z, both directions, each 2 pi 26 long (one revolution of the outermost circle, several of the
// inner ones). For steps 1, 0.5, 0.25, 0.125: lines and points
// integrated per second (threads 1), and the largest radius error over every point of every line as a
// counter, so that a step can be chosen by what it costs and what it misses.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "povstream/scene/streamlines.hpp"

using povstream::scene::integrate_streamlines;
using povstream::scene::StreamlineOptions;
using povstream::scene::VectorGrid;
using Vec = std::array<double, 3>;

namespace {

constexpr int kN = 64;
constexpr double kCentre = (kN - 1) / 2.0;  // samples at 0 .. 63

VectorGrid rotation() {
  VectorGrid g;
  g.n = {kN, kN, kN};
  g.values.resize(3 * static_cast<std::size_t>(kN) * kN * kN);
  for (int k = 0; k < kN; ++k)
    for (int j = 0; j < kN; ++j)
      for (int i = 0; i < kN; ++i) {
        double* v = g.values.data() + 3 * (i + kN * (j + static_cast<std::size_t>(kN) * k));
        v[0] = -(j - kCentre), v[1] = i - kCentre, v[2] = 0;
      }
  return g;
}

std::vector<Vec> seeds() {
  std::vector<Vec> s;
  for (int i = 0; i < 256; ++i) {
    const double r = 6 + 20.0 * (i % 16) / 15, angle = 0.37 * i;
    s.push_back({kCentre + r * std::cos(angle), kCentre + r * std::sin(angle), 1.0 + (i * 61) % 62});
  }
  return s;
}

void BM_Rotation(benchmark::State& state) {
  static const VectorGrid grid = rotation();
  static const std::vector<Vec> seed_list = seeds();
  StreamlineOptions o;
  o.step = 1.0 / static_cast<double>(state.range(0));
  o.max_length = 2 * 3.14159265358979323846 * 26;
  std::size_t points = 0;
  double radius_error = 0;
  for (auto _ : state) {
    const auto lines = integrate_streamlines(grid, seed_list, o, 1);
    benchmark::DoNotOptimize(lines.data());
    state.PauseTiming();
    for (std::size_t l = 0; l < lines.size(); ++l) {
      const Vec& s = seed_list[l];
      const double R = std::hypot(s[0] - kCentre, s[1] - kCentre);
      points += lines[l].points.size();
      for (const Vec& p : lines[l].points)
        radius_error = std::max(radius_error, std::abs(std::hypot(p[0] - kCentre, p[1] - kCentre) - R));
    }
    state.ResumeTiming();
  }
  state.counters["lines_per_s"] =
      benchmark::Counter(static_cast<double>(seed_list.size()) * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["points_per_s"] = benchmark::Counter(static_cast<double>(points), benchmark::Counter::kIsRate);
  state.counters["radius_error"] = radius_error;
  state.counters["step"] = o.step;
}

}  // namespace

BENCHMARK(BM_Rotation)->ArgName("inv_step")->Arg(1)->Arg(2)->Arg(4)->Arg(8)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
