#pragma once
// Streamlines of a VectorField: RK4 in arc length through a trilinearly interpolated grid of samples, each
// end stopped on the box, at a wall, at a stagnation point or at a length. Pure numerics (std only): the
// server's VectorField stage turns the lines into SDL, the tests check the integrator's order against
// analytic flows.
#include <array>
#include <cstddef>
#include <vector>

namespace povstream::scene {

// Samples of a vector field on a regular grid: sample (i, j, k) lies at origin + spacing * (i, j, k)
// (solver frame, cell units: the centre of 1-based cell c is c - 0.5). values: 3 per sample, x fastest
// (i, then j, then k), components innermost: values[3 * (i + n[0] * (j + n[1] * k)) + c].
// A grid with an axis of no samples is empty; otherwise values must hold exactly 3 n[0] n[1] n[2]
// numbers, spacing must be finite and > 0 and origin finite (std::invalid_argument otherwise).
struct VectorGrid {
  std::array<int, 3> n{0, 0, 0};
  std::array<double, 3> origin{0, 0, 0};
  double spacing = 1;
  std::vector<double> values;
  // A sample is solid (inside a wall or obstacle) when all three of its components are exactly 0 or
  // any is not finite: what an LBM solver leaves in its obstacle cells. (i, j, k) must be a sample.
  bool solid(int i, int j, int k) const;
};

enum class StreamDirection { Forward, Backward, Both };
enum class StreamStop { Box, Wall, Stagnation, Length };  // why one end of a line ended
const char* stop_name(StreamStop s);                       // "box", "wall", "stagnation", "length"

struct StreamlineOptions {
  double step = 0.5;         // arc length of one RK4 step, cells (finite, > 0)
  double max_length = 1000;  // of each direction, cells (finite, >= 0)
  double stop_speed = 0;     // absolute speed below which a line stops (stagnation); 0: only exactly 0
  StreamDirection direction = StreamDirection::Both;
};

// One line. An end that was not integrated (Forward or Backward only) has stop Length and no points.
struct Streamline {
  std::vector<std::array<double, 3>> points;  // from the backward end through the seed to the forward end
  std::vector<double> speed;                  // |u| interpolated at each point
  std::size_t seed_index = 0;                 // points[seed_index] is the seed
  StreamStop backward_stop = StreamStop::Length, forward_stop = StreamStop::Length;
};

// Integrates one streamline per seed (a seed outside the grid's box or in a wall gives a line of no
// points, so that lines stay in seed order). Deterministic: the same bytes for the same input, on any
// thread count (lines may be integrated on `threads` threads; 1 is fine).
//
// dx/ds = u(x)/|u(x)|, classic RK4 with a fixed step (the last one of a direction shorter, to end at
// max_length exactly). A direction ends where its next step would fail, found by bisection on the step's
// length: when the step's end leaves the box (the line then ends on the face, to the last bit), when a
// stage or the end lies in a wall (the sample nearest to it is solid; within 1e-6 cells of it, outside),
// or when the speed at a stage or at the end is <= stop_speed or the direction at a stage turns by more
// than 90 degrees from the step's first (the line ran into a zero of the field between two points; within
// 1e-6 cells). RK4's stages may reach past a face by less than a step: they see the field clamped to the
// box. A direction takes at most ceil(max_length / step) + 64 steps. The seed itself stops both directions
// at Stagnation when its speed is <= stop_speed.
//
// Along an axis of one sample the field is constant and its component along that axis is dropped: the
// line stays in the grid's plane (and a seed must lie in it), speeds are those of the remaining
// components.
std::vector<Streamline> integrate_streamlines(const VectorGrid& grid,
                                              const std::vector<std::array<double, 3>>& seeds,
                                              const StreamlineOptions& options, int threads = 1);

// Trilinear interpolation of the field at p (solver frame, cell units), clamped to the grid's box. Solid
// samples count as 0 (no-slip walls). An empty grid, or a p with a non-finite coordinate, gives 0.
std::array<double, 3> interpolate(const VectorGrid& grid, const std::array<double, 3>& p);

}  // namespace povstream::scene
