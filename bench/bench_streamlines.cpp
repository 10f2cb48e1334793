// The VectorField's streamline integrator (scene/streamlines.hpp): speed against error, against VTK's
// vtkStreamTracer when built with VTK.
//
// A 64^3 grid of a solid-body rotation about the z axis through the box's centre (a linear field:
// trilinear interpolation is exact, so the error is RK4's alone); 256 seeds at radii 6..26 on planes
// across z, both directions, each 2 pi 26 long (one revolution of the outermost circle, several of the
// inner ones). For steps 1, 0.5, 0.25, 0.125: lines and points
// integrated per second (threads 1), and the largest radius error over every point of every line as a
// counter, so that a step can be chosen by what it costs and what it misses.
//
// BM_RotationVtk (POVSTREAM_HAVE_VTK): vtkStreamTracer on the same samples (a vtkImageData, point data
// vectors, trilinear in its voxels as ours), the same seeds, RK4 with the same fixed step in length units,
// both directions, the same length per direction, terminal speed 0, on one thread. The comparison is of
// the same integral: VTK's tracer normalizes the velocity inside each step (SetNormalizeVector around
// ComputeNextStep), so with LENGTH_UNIT it too integrates the unit tangent in arc length, as ours does. What
// differs: VTK stores its output points in single precision (so radius_error_f32, our points rounded to
// float, is the figure to set beside its radius_error), interpolates the input's vectors at every point
// (ours its speed), evaluates the field at a step's start again (ours reuses the last step's end) and finds
// the box by leaving it, not by bisection (no line here reaches a face). Only Update() is timed, as only
// integrate_streamlines is for ours; reading the lines back is not.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "povstream/scene/streamlines.hpp"
#ifdef POVSTREAM_HAVE_VTK
#include "streamlines_vtk.hpp"
#endif

using povstream::scene::integrate_streamlines;
using povstream::scene::StreamlineOptions;
using povstream::scene::VectorGrid;
using Vec = std::array<double, 3>;

namespace {

constexpr int kN = 64;
constexpr double kCentre = (kN - 1) / 2.0;  // samples at 0 .. 63
constexpr double kLength = 2 * 3.14159265358979323846 * 26;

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

const VectorGrid& grid() {
  static const VectorGrid g = rotation();
  return g;
}

const std::vector<Vec>& seed_list() {
  static const std::vector<Vec> s = seeds();
  return s;
}

double step_of(const benchmark::State& state) {
  return 1.0 / static_cast<double>(state.range(0));
}

// What both implementations are measured by: the points of their lines, and the largest distance of a
// point from its seed's circle, as computed and rounded to float (the precision VTK stores points in).
struct Tally {
  std::size_t points = 0;
  double radius_error = 0, radius_error_f32 = 0;

  void add(const std::vector<Vec>& line, const Vec& seed) {
    const double R = std::hypot(seed[0] - kCentre, seed[1] - kCentre);
    points += line.size();
    for (const Vec& p : line) {
      radius_error = std::max(radius_error, std::abs(std::hypot(p[0] - kCentre, p[1] - kCentre) - R));
      const double x = static_cast<float>(p[0]), y = static_cast<float>(p[1]);
      radius_error_f32 = std::max(radius_error_f32, std::abs(std::hypot(x - kCentre, y - kCentre) - R));
    }
  }

  void report(benchmark::State& state) const {
    const double lines = static_cast<double>(seed_list().size()) * static_cast<double>(state.iterations());
    state.counters["lines_per_s"] = benchmark::Counter(lines, benchmark::Counter::kIsRate);
    state.counters["points_per_s"] = benchmark::Counter(static_cast<double>(points), benchmark::Counter::kIsRate);
    state.counters["points_per_line"] = static_cast<double>(points) / lines;
    state.counters["radius_error"] = radius_error;
    state.counters["radius_error_f32"] = radius_error_f32;
    state.counters["step"] = step_of(state);
  }
};

void BM_Rotation(benchmark::State& state) {
  StreamlineOptions o;
  o.step = step_of(state);
  o.max_length = kLength;
  Tally tally;
  for (auto _ : state) {
    const auto lines = integrate_streamlines(grid(), seed_list(), o, 1);
    benchmark::DoNotOptimize(lines.data());
    state.PauseTiming();
    for (std::size_t l = 0; l < lines.size(); ++l) tally.add(lines[l].points, seed_list()[l]);
    state.ResumeTiming();
  }
  tally.report(state);
}

#ifdef POVSTREAM_HAVE_VTK
void BM_RotationVtk(benchmark::State& state) {
  povstream::bench::vtk_threads(1);
  povstream::bench::VtkStreamTracer tracer(grid(), seed_list(), step_of(state), kLength);
  Tally tally;
  for (auto _ : state) {
    tracer.run();
    state.PauseTiming();
    const auto lines = tracer.lines();
    for (std::size_t l = 0; l < lines.size(); ++l) tally.add(lines[l], seed_list()[l]);
    state.ResumeTiming();
  }
  tally.report(state);
}
#endif

}  // namespace

BENCHMARK(BM_Rotation)->ArgName("inv_step")->Arg(1)->Arg(2)->Arg(4)->Arg(8)->Unit(benchmark::kMillisecond);
#ifdef POVSTREAM_HAVE_VTK
BENCHMARK(BM_RotationVtk)->ArgName("inv_step")->Arg(1)->Arg(2)->Arg(4)->Arg(8)->Unit(benchmark::kMillisecond);
#endif
BENCHMARK_MAIN();
