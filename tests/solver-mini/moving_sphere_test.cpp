// The moving sphere (moving_sphere.hpp): its drag against Stokes' law with Hasimoto's correction for a
// periodic array, and its independence of the decomposition (the same force, torque and path on one rank
// as on all ranks of MPI_COMM_WORLD; the same fields bit for bit while the motion is prescribed).
#include "povstream/lbm/moving_sphere.hpp"

#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "povstream/lbm/comm.hpp"
#include "povstream/lbm/solver.hpp"

using namespace povstream::lbm;

namespace {

constexpr double kPi = 3.14159265358979323846;

int world_rank() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}
int world_size() {
  int n = 0;
  MPI_Comm_size(MPI_COMM_WORLD, &n);
  return n;
}

// Hasimoto (1959): the drag on a sphere of a simple cubic array at solid fraction c, relative to
// Stokes' 6 pi mu R U (leading terms, valid for c << 1).
double hasimoto(double c) {
  return 1.0 / (1.0 - 1.7601 * std::cbrt(c) + c - 1.5593 * c * c);
}

struct DragResult {
  double ratio = 0;     // mean drag / (6 pi mu R U)
  double spread = 0;    // (max - min) / mean of the drag over the averaging window
  double momentum = 0;  // |fluid momentum along x| / (rho0 U cells) at the end
};

// A sphere translating at U along x through a fully periodic box of L^3 cells. The fluid gets back each
// step what the sphere took from it as a uniform body force, so its total momentum stays zero: the
// sphere moves relative to fluid at rest on average, as in Hasimoto's array. The drag is averaged over
// the steps in which the sphere advances exactly one cell (the staircase repeats with period one cell).
DragResult translating_drag(MPI_Comm world, int L, double R, double U, double tau, int settle) {
  Params p;
  p.domain = {L, L, L};
  p.periodic = {true, true, true};
  p.tau = tau;
  Comm comm(world, p.domain, p.periodic);
  Solver s(p, comm);
  MovingSphereParams sp;
  sp.radius = R;
  sp.position = {0.5 * L + 0.25, 0.5 * L + 0.1, 0.5 * L - 0.2};
  sp.velocity = {U, 0, 0};
  MovingSphere sphere(s, sp);
  const int window = int(std::lround(1.0 / U));
  const double cells = double(L) * L * L;
  double sum = 0, lo = 1e300, hi = -1e300;
  for (int t = 0; t < settle + window; ++t) {
    s.step();
    const auto& st = sphere.state();
    s.set_force({st.force[0] / (cells - st.covered_cells), st.force[1] / (cells - st.covered_cells),
                 st.force[2] / (cells - st.covered_cells)});
    if (t >= settle) {
      const double drag = -st.force[0];
      sum += drag;
      lo = std::min(lo, drag);
      hi = std::max(hi, drag);
    }
  }
  const double mean = sum / window;
  const double mu = p.initial_density * p.viscosity();
  DragResult r;
  r.ratio = mean / (6 * kPi * mu * R * U);
  r.spread = (hi - lo) / mean;
  s.compute_macroscopic();
  const auto& u = s.velocity();
  const auto& rho = s.density();
  const BlockGeometry& b = s.block();
  double jx = 0;
  for (int k = 1; k <= b.n[2]; ++k)
    for (int j = 1; j <= b.n[1]; ++j)
      for (int i = 1; i <= b.n[0]; ++i) {
        const auto x = b.index(i, j, k);
        if (!s.covered(x)) jx += rho[x] * u[3 * x];
      }
  r.momentum = std::fabs(comm.sum(jx)) / (p.initial_density * U * cells);
  return r;
}

TEST(MovingSphere, StokesDragWithHasimotoCorrection) {
  const int L = 32;
  const double R = 4.0, U = 0.004;
  const DragResult r = translating_drag(MPI_COMM_WORLD, L, R, U, 1.0, 600);
  const double c = 4.0 / 3.0 * kPi * R * R * R / (double(L) * L * L);
  const double expected = hasimoto(c);
  if (world_rank() == 0)
    std::printf(
        "[   NOTE   ] L %d R %g U %g Re %.3g: F/(6 pi mu R U) = %.5f, Hasimoto %.5f (c = %.5f): %+.2f %%, "
        "spread over a cell %.2g, fluid momentum %.2g\n",
        L, R, U, U * 2 * R / ((1.0 - 0.5) / 3), r.ratio, expected, c, 100 * (r.ratio / expected - 1),
        r.spread, r.momentum);
  EXPECT_NEAR(r.ratio / expected, 1.0, 0.02);
  EXPECT_LT(r.momentum, 2e-3);
}

// A sphere turning at Omega about z at a fixed place in a periodic box: the steady torque against
// Stokes' -8 pi mu R^3 Omega (the periodic images of a rotlet act at O(R^3 / L^3) = O(c)).
TEST(MovingSphere, StokesTorqueOnARotatingSphere) {
  Params p;
  p.domain = {32, 32, 32};
  p.periodic = {true, true, true};
  p.tau = 1.0;
  Comm comm(MPI_COMM_WORLD, p.domain, p.periodic);
  Solver s(p, comm);
  MovingSphereParams sp;
  sp.radius = 4;
  sp.position = {16.0, 16.0, 16.0};
  sp.angular_velocity = {0, 0, 1e-3};
  MovingSphere sphere(s, sp);
  for (int t = 0; t < 800; ++t) s.step();
  const double mu = p.initial_density * p.viscosity();
  const double stokes = -8 * kPi * mu * 64.0 * 1e-3;
  const double ratio = sphere.state().torque[2] / stokes;
  // T ~ R^3 makes the torque sensitive to where the staircase surface acts: the hydrodynamic radius
  // R_h = R ratio^(1/3) lies a constant offset outside R (0.077 at R = 4, 0.073 at R = 6 and L = 48).
  const double offset = sp.radius * (std::cbrt(ratio) - 1);
  if (world_rank() == 0)
    std::printf(
        "[   NOTE   ] rotating sphere R 4, L 32: T_z / (-8 pi mu R^3 Omega) = %.5f (R_h = R + %.3f), "
        "|F| %.2g\n",
        ratio, offset, std::hypot(sphere.state().force[0], sphere.state().force[1], sphere.state().force[2]));
  EXPECT_GT(offset, 0.0);
  EXPECT_LT(offset, 0.15);
  EXPECT_NEAR(sphere.state().torque[0] / stokes, 0.0, 1e-9);
  EXPECT_NEAR(sphere.state().torque[1] / stokes, 0.0, 1e-9);
  EXPECT_LT(std::hypot(sphere.state().force[0], sphere.state().force[1], sphere.state().force[2]), 1e-10);
}

// A sphere moving with the fluid (both at U) feels no force: the link terms and the momentum of the
// cells it covers and uncovers cancel (Galilean invariance of the momentum exchange, to O(U^2)).
TEST(MovingSphere, CoMovingWithTheFluidFeelsNoDrag) {
  Params p;
  p.domain = {16, 16, 16};
  p.periodic = {true, true, true};
  p.tau = 1.0;
  const double U = 0.02;
  p.initial_velocity = {U, 0, 0};
  Comm comm(MPI_COMM_WORLD, p.domain, p.periodic);
  Solver s(p, comm);
  MovingSphereParams sp;
  sp.radius = 3;
  sp.position = {8.3, 8.1, 7.8};
  sp.velocity = {U, 0, 0};
  MovingSphere sphere(s, sp);
  double sum = 0;
  const int steps = 200;  // four cells
  for (int t = 0; t < steps; ++t) {
    s.step();
    sum += sphere.state().force[0];
  }
  const double mu = p.initial_density * p.viscosity();
  const double drag_scale = 6 * kPi * mu * sp.radius * U;
  if (world_rank() == 0)
    std::printf("[   NOTE   ] co-moving sphere: mean F_x / (6 pi mu R U) = %.3g\n", sum / steps / drag_scale);
  EXPECT_LT(std::fabs(sum / steps) / drag_scale, 0.02);
}

struct History {
  std::vector<double> values;  // per step: force, torque, position, velocity, angular velocity (15)
  std::vector<double> rho;     // final density, whole domain (rank 0)
  std::vector<int> owners;     // per step: how many ranks own the sphere
};

// A closed box, the sphere crossing the middle planes of every axis, turning, with cells covered and
// uncovered every few steps. `free`: it falls under oblique gravity after an initial push.
History run_box(MPI_Comm world, bool free, int steps) {
  Params p;
  p.domain = {22, 18, 16};
  p.tau = 0.7;
  Comm comm(world, p.domain, p.periodic);
  Solver s(p, comm);
  MovingSphereParams sp;
  sp.radius = 3.3;
  sp.position = {7.3, 6.6, 5.9};
  sp.velocity = {0.05, 0.04, 0.03};
  sp.angular_velocity = {0.002, -0.003, 0.004};
  if (free) {
    sp.motion = MovingSphereParams::Motion::Free;
    sp.density = 3;
    sp.gravity = {1e-3, 8e-4, 6e-4};
  }
  MovingSphere sphere(s, sp);
  History h;
  for (int t = 0; t < steps; ++t) {
    s.step();
    const auto& st = sphere.state();
    for (const auto* v : {&st.force, &st.torque, &st.position, &st.velocity, &st.angular_velocity})
      h.values.insert(h.values.end(), v->begin(), v->end());
    int mine = sphere.owned() ? 1 : 0, owners = 0;
    MPI_Allreduce(&mine, &owners, 1, MPI_INT, MPI_SUM, world);
    h.owners.push_back(owners);
  }
  s.compute_macroscopic();
  h.rho = s.gather_density();
  return h;
}

// Rank 0 alone (a one-rank communicator), then all ranks; the serial result is broadcast.
void compare_decompositions(bool free, int steps, double tolerance) {
  MPI_Comm self = MPI_COMM_NULL;
  MPI_Comm_split(MPI_COMM_WORLD, world_rank() == 0 ? 0 : MPI_UNDEFINED, 0, &self);
  History serial;
  if (self != MPI_COMM_NULL) {
    serial = run_box(self, free, steps);
    MPI_Comm_free(&self);
  }
  const History all = run_box(MPI_COMM_WORLD, free, steps);
  serial.values.resize(all.values.size());
  MPI_Bcast(serial.values.data(), int(serial.values.size()), MPI_DOUBLE, 0, MPI_COMM_WORLD);
  double fmax = 0, worst = 0;
  for (int t = 0; t < steps; ++t)
    for (int a = 0; a < 3; ++a) fmax = std::max(fmax, std::fabs(serial.values[15 * t + a]));
  for (std::size_t i = 0; i < all.values.size(); ++i) {
    const double scale = (i % 15) < 3 ? fmax : std::max(1.0, std::fabs(serial.values[i]));
    worst = std::max(worst, std::fabs(all.values[i] - serial.values[i]) / scale);
  }
  if (world_rank() == 0)
    std::printf(
        "[   NOTE   ] %s motion, %d steps, 1 vs %d ranks: largest difference %.3g (force relative to "
        "max |F| %.3g)\n",
        free ? "free" : "prescribed", steps, world_size(), worst, fmax);
  EXPECT_LE(worst, tolerance);
  for (int t = 0; t < steps; ++t) ASSERT_EQ(all.owners[t], 1) << "step " << t + 1;
  if (world_rank() == 0) {
    ASSERT_EQ(serial.rho.size(), all.rho.size());
    if (!free) {
      // The motion does not depend on the force: the fields are the same bit for bit.
      for (std::size_t i = 0; i < all.rho.size(); ++i) ASSERT_EQ(all.rho[i], serial.rho[i]) << "cell " << i;
    }
  }
  // The sphere has crossed each middle plane (a block border for 2 or more blocks along that axis).
  const double* x0 = &all.values[6];
  const double* x1 = &all.values[15 * (steps - 1) + 6];
  EXPECT_LT(x0[0], 11);
  EXPECT_GT(x1[0], 11);
  EXPECT_LT(x0[1], 9);
  EXPECT_GT(x1[1], 9);
  EXPECT_LT(x0[2], 8);
  EXPECT_GT(x1[2], 8);
}

TEST(MovingSphere, PrescribedMotionIndependentOfDecomposition) {
  compare_decompositions(false, 120, 1e-12);
}

TEST(MovingSphere, FreeMotionIndependentOfDecomposition) {
  compare_decompositions(true, 160, 1e-10);
}

// A sphere at rest in fluid at rest feels nothing, and the fluid stays at rest.
TEST(MovingSphere, AtRestInFluidAtRest) {
  Params p;
  p.domain = {12, 12, 12};
  Comm comm(MPI_COMM_WORLD, p.domain, p.periodic);
  Solver s(p, comm);
  MovingSphereParams sp;
  sp.radius = 3;
  sp.position = {6.2, 5.9, 6.1};
  MovingSphere sphere(s, sp);
  for (int t = 0; t < 20; ++t) s.step();
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(sphere.state().force[a], 0, 1e-13);
    EXPECT_NEAR(sphere.state().torque[a], 0, 1e-13);
  }
  EXPECT_GT(sphere.state().links, 0);
  s.compute_macroscopic();
  EXPECT_LT(s.diagnostics().max_speed, 1e-15);
}

TEST(MovingSphere, RejectsSpheresThatDoNotFit) {
  Params p;
  p.domain = {12, 12, 12};
  MovingSphereParams sp;
  sp.radius = 3;
  sp.position = {3.5, 6, 6};  // 0.5 cells from the xmin wall
  EXPECT_THROW(sp.validate(p), std::invalid_argument);
  sp.position = {6, 6, 6};
  EXPECT_NO_THROW(sp.validate(p));
  sp.radius = 0.5;
  EXPECT_THROW(sp.validate(p), std::invalid_argument);
  sp.radius = 5.5;
  p.periodic = {true, true, true};
  EXPECT_THROW(sp.validate(p), std::invalid_argument);
  sp.radius = 3;
  sp.velocity = {std::nan(""), 0, 0};
  EXPECT_THROW(sp.validate(p), std::invalid_argument);
}

}  // namespace
