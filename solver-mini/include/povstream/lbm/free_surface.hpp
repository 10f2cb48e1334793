#pragma once
// A free-surface lattice-Boltzmann solver (Koerner et al. 2005, "Lattice Boltzmann model for free surface
// flow for modeling foaming"), on the same D3Q19 lattice and Cartesian decomposition as Solver.
//
// Cells are liquid, interface or gas (and wall: the ghost layer at non-periodic faces). Only liquid and
// interface cells carry populations. Every cell has a mass m; liquid cells m = rho, gas cells m = 0,
// interface cells 0 <= m <= rho roughly. The fill level is eps = m / rho. One time step:
//   1. halo exchange (populations; cell types and fill levels were exchanged at the end of the last step);
//   2. for every liquid and interface cell: pull-stream. A population coming from a gas cell is
//      reconstructed with the gas density: f_q(x) = f_eq_q(rho_G, u) + f_eq_qbar(rho_G, u) - f*_qbar(x),
//      u the cell's velocity of the last step; from a wall it is bounced back (no-slip). The interface
//      cell's mass changes by what crosses each link to a liquid or interface neighbour,
//      dm = sum_q w_q (f*_q(x - c_q) - f*_qbar(x)), w_q = 1 (liquid neighbour) or (eps(x) + eps(n)) / 2
//      (interface neighbour): the same amount, with the opposite sign, is what the neighbour computes,
//      so mass moves between cells and is conserved to round-off. Then collide (BGK or TRT, Guo forcing
//      with the force density rho g);
//   3. cell conversion, in phases, each a function of the cell and its neighbours' state of the phase
//      before (the halo is exchanged between phases, so the outcome does not depend on the decomposition):
//      a. an interface cell with m > (1 + kappa) rho is filled, with m < -kappa rho emptied;
//      b. a gas cell next to a filled cell becomes interface (populations: equilibrium at the mean rho
//         and u of its liquid and interface neighbours); an emptied cell next to a filled one stays
//         interface;
//      c. a liquid cell next to an emptied cell becomes interface: the interface layer stays closed
//         (no gas cell is ever a neighbour of a liquid cell);
//      d. the excess mass (m - rho of a filled cell, m of an emptied one) is shared equally among its
//         interface neighbours (not among converting ones); a cell without any keeps it as lost mass
//         (counted: Diagnostics::mass_lost).
//      Then filled cells are liquid (m = rho), emptied cells gas (m = 0).
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "povstream/lbm/comm.hpp"
#include "povstream/lbm/lattice.hpp"
#include "povstream/lbm/solver.hpp"

namespace povstream::lbm {

// Cell types of the free-surface solver (one byte per allocated cell). The conversion marks exist only
// during the conversion phases of a step.
enum CellType : std::uint8_t {
  GAS = 0,
  INTERFACE = 1,
  LIQUID = 2,
  WALL = 3,
  TO_FILL = 4,   // interface cell that becomes liquid
  TO_EMPTY = 5,  // interface cell that becomes gas
  NEW_INTERFACE = 6
};

struct FreeSurfaceParams {
  std::array<int, 3> domain{10, 10, 10};
  Collision collision = Collision::TRT;
  double tau = 0.6;
  double magic = 3.0 / 16.0;
  std::array<double, 3> gravity{0, 0, 0};             // acceleration (force per mass), lattice units
  std::array<bool, 3> periodic{false, false, false};  // the other faces are no-slip walls
  std::vector<CellBox3> liquid;                       // initial liquid: boxes of cells (1-based, inclusive)
  double gas_density = 1.0;                           // rho_G: the gas pressure, rho_G / 3
  double initial_density = 1.0;                       // of the initial liquid (at rest)
  double threshold = 1e-3;                            // kappa of the fill/empty conversion
  double max_velocity = 0.3;                          // instability threshold of |u|

  // Throws std::invalid_argument naming the parameter.
  void validate() const;
};

struct FreeSurfaceDiagnostics {
  double mass = 0;       // sum of m over all cells, all ranks
  double mass_lost = 0;  // excess mass of conversions with no interface neighbour, summed over the run
  double volume = 0;     // sum of the fill levels (liquid 1, interface eps clamped to 0..1)
  double max_speed = 0;  // over liquid and interface cells
  double min_density = 0, max_density = 0;
  std::int64_t liquid_cells = 0, interface_cells = 0;
};

class FreeSurfaceSolver {
 public:
  using L = D3Q19;
  // Collective. Throws std::invalid_argument on bad parameters.
  FreeSurfaceSolver(const FreeSurfaceParams& params, Comm& comm);

  void step();
  std::int64_t time_step() const { return step_; }

  // rho and u (interleaved) of the last step, allocation layout of comm.block(); gas cells rho_G, u = 0.
  const std::vector<double>& density() const { return rho_; }
  const std::vector<double>& velocity() const { return u_; }
  // Fill levels 0..1 (liquid 1, gas 0, interface m / rho clamped), allocation layout, ghost layer 0.
  const std::vector<double>& fill_levels();
  const std::vector<std::uint8_t>& types() const { return type_; }
  const std::vector<double>& mass() const { return mass_; }

  FreeSurfaceDiagnostics diagnostics() const;  // collective
  // Collective: NaN/inf or |u| > max_velocity in a liquid or interface cell; the smallest global index.
  std::optional<Instability> check() const;

  // Collective; rank 0 gets the whole domain (x fastest).
  std::vector<double> gather_density() const { return comm_.gather(rho_.data(), 1); }
  std::vector<double> gather_velocity() const { return comm_.gather(u_.data(), 3); }
  std::vector<double> gather_fill_levels();
  std::vector<double> gather_types() const;

  const FreeSurfaceParams& params() const { return params_; }
  const BlockGeometry& block() const { return comm_.block(); }
  const Comm& comm() const { return comm_; }
  std::vector<double>& populations() { return src_; }

 private:
  void initialize();
  void sweep();
  void convert();
  template <class T>
  void exchange(std::vector<T>& field, int components = 1);
  double level(std::ptrdiff_t x) const;
  void classify();  // status_ of the interior cells from type_, then its halo

  FreeSurfaceParams params_;
  Comm& comm_;
  double omega_plus_ = 1, omega_minus_ = 1;
  std::int64_t step_ = 0;
  double mass_lost_ = 0;  // this rank's share
  std::vector<double> src_, dst_;
  std::vector<double> rho_, u_, mass_, eps_, share_, levels_;
  std::vector<std::uint8_t> type_;
  // Interface cells' neighbourhood (Thuerey's mass exchange table): standard, no liquid, no gas neighbour.
  static constexpr std::uint8_t kStandard = 0, kNoLiquid = 1, kNoGas = 2;
  std::vector<std::uint8_t> status_;
  std::vector<std::ptrdiff_t> cells_;  // interior cells, allocation indices, x fastest
  std::array<std::ptrdiff_t, 19> offset_{};
  std::vector<unsigned char> send_, recv_;
};

}  // namespace povstream::lbm
