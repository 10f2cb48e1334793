#pragma once
// A rigid sphere moving through the fluid of a Solver: moving-boundary bounce-back, refilling of the cells
// it uncovers, and the hydrodynamic force and torque by momentum exchange.
//
// Units are lattice units; positions are in cells of the solver's frame: the cell with 1-based global
// index i spans [i - 1, i] along each axis (its centre is at i - 0.5). A cell is covered by the sphere when
// its centre lies within `radius` of the sphere's centre (the minimum image on periodic axes).
//
// One step (Solver::step calls before_sweep and after_sweep; the sphere is at X(t) during step t):
//   * links: every fluid cell x whose neighbour x - c_q is covered pulls the bounced population (Ladd)
//       f_q(x) = f*_qbar(x) + 2 w_q rho0 (c_q . u_b) / c_s^2,   u_b = U + Omega x (x_w - X),
//     x_w = x - c_q / 2 the link's mid-point (the wall), rho0 = the solver's initial density. The fluid's
//     momentum changes by c_q (f*_qbar + f_q); the sphere gets the opposite: F_link = -c_q (f*_qbar + f_q)
//     and the torque (x_w - X) x F_link;
//   * after the sweep the sphere moves to X(t + 1). A cell it uncovers becomes fluid at the equilibrium
//     f_eq(rho0, u_b(cell centre)); a cell it covers leaves the fluid. Both exchange momentum with the
//     sphere (Aidun, Lu & Ding 1998): + sum_q c_q f_q of a covered cell, - rho0 u_b of an uncovered one.
//     This momentum is added to the force of the next step. Covered cells hold f_eq(rho0, u_b) (their
//     values are never read by the fluid: every link reads the bounced value);
//   * the force and torque are summed over the ranks (each rank sums the links of its own fluid cells
//     and its own covered cells), so every rank knows the same total; the sphere's state is integrated
//     on every rank alike.
//
// Motion: Prescribed keeps U and Omega as given; Free integrates Newton-Euler explicitly,
//   m dU/dt = F + (rho_s - rho0) V g,  I dOmega/dt = T,  m = rho_s V, V = 4/3 pi R^3, I = 2/5 m R^2,
// (the fluid carries no hydrostatic pressure, so the buoyancy enters with g explicitly) then
// X(t+1) = X(t) + U(t+1), and the rotation quaternion turns by Omega(t+1).
// There is no contact model: a velocity component that would bring the sphere within one cell of a wall
// (a non-periodic face) is set to zero, so a sphere comes to rest in front of a wall.
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "povstream/lbm/solver.hpp"

namespace povstream::lbm {

struct MovingSphereParams {
  std::uint64_t id = 1;
  double radius = 4;
  std::array<double, 3> position{0, 0, 0};  // centre
  std::array<double, 3> velocity{0, 0, 0};  // U (initial U for Free)
  std::array<double, 3> angular_velocity{0, 0, 0};
  enum class Motion { Prescribed, Free } motion = Motion::Prescribed;
  double density = 10;                     // rho_s of the solid (Free), in the fluid's density units
  std::array<double, 3> gravity{0, 0, 0};  // acceleration g (Free)
  // Throws std::invalid_argument naming the parameter if the sphere does not fit the solver's domain.
  void validate(const Params& solver) const;
};

struct SphereState {
  std::array<double, 3> position{0, 0, 0};
  std::array<double, 4> rotation{1, 0, 0, 0};  // unit quaternion w, x, y, z: body -> solver frame
  std::array<double, 3> velocity{0, 0, 0};
  std::array<double, 3> angular_velocity{0, 0, 0};
  std::array<double, 3> force{0, 0, 0};   // hydrodynamic force of the last step (all ranks)
  std::array<double, 3> torque{0, 0, 0};  // about the centre
  std::int64_t covered_cells = 0;         // cells covered during the last step (all ranks)
  std::int64_t links = 0;                 // boundary links of the last step (all ranks)
};

class MovingSphere final : public MovingBoundary {
 public:
  // Collective over the solver's ranks. Covers the sphere's cells (the fluid there is removed) and
  // attaches itself to `solver`, which must outlive it. Throws std::invalid_argument on bad parameters.
  MovingSphere(Solver& solver, const MovingSphereParams& params);
  MovingSphere(const MovingSphere&) = delete;
  MovingSphere& operator=(const MovingSphere&) = delete;

  const MovingSphereParams& params() const { return params_; }
  // After Solver::step(): the sphere at the new time, with the force and torque of that step.
  const SphereState& state() const { return state_; }
  // This rank's block holds the centre (exactly one rank does).
  bool owned() const;

  void before_sweep(double* src) override;
  void after_sweep(double* dst) override;

 private:
  struct Near {  // local indices along an axis near the centre, with the centre-to-cell offset
    int local;
    double delta;
  };
  void near_axis(int axis, double reach, std::vector<Near>& out) const;
  double wrapped(int axis, double d) const;
  std::array<double, 3> wall_velocity(const double r[3]) const;
  void cover(bool initial, double* f);
  void move();

  Solver& solver_;
  MovingSphereParams params_;
  SphereState state_;
  std::vector<std::ptrdiff_t> cells_;  // covered cells (allocation index, ghosts included)
  std::array<std::vector<Near>, 3> near_;
  double local_[8] = {0, 0, 0, 0, 0, 0, 0, 0};  // this rank's force, torque, covered cells, links
  double exchange_[6] = {0, 0, 0, 0, 0, 0};     // momentum of covered/uncovered cells, for the next step
};

}  // namespace povstream::lbm
