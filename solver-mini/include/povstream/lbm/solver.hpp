#pragma once
// lbm-mini: a small D3Q19 lattice-Boltzmann solver on a Cartesian MPI decomposition.
//
// Scheme (lattice units: dx = dt = 1, c_s^2 = 1/3):
//   * two grids (src, dst), populations in SoA layout (19 arrays, x fastest, one ghost layer);
//   * one fused sweep per step: pull-stream f_q(x) = f*_q(x - c_q) from src, compute rho and u, collide
//     (BGK or TRT), write f*(x) to dst; swap. src always holds post-collision populations;
//   * boundaries are link-wise and applied before the sweep by writing, for every link (fluid cell x,
//     direction q) whose source x - c_q is not fluid, the value that x pulls into src at x - c_q
//     (a ghost or obstacle cell). Every rule only reads cell x itself, so results are independent of
//     the decomposition, bit for bit;
//   * equilibrium: f_eq = w rho (1 + 3 c.u + 9/2 (c.u)^2 - 3/2 u^2) (compressible, 2nd order);
//   * viscosity nu = (tau - 1/2) / 3; TRT: tau+ = tau, tau- = 1/2 + Lambda / (tau+ - 1/2);
//   * body force: Guo forcing (u = (sum c f + F/2)/rho, source term split into its symmetric part,
//     relaxed with tau+, and antisymmetric part, relaxed with tau-). F is a force density.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "povstream/lbm/comm.hpp"
#include "povstream/lbm/lattice.hpp"

namespace povstream::lbm {

enum class Collision { BGK, TRT };

// Faces in the order xmin, xmax, ymin, ymax, zmin, zmax: face = 2 * axis + (max side ? 1 : 0).
enum Face { XMin = 0, XMax, YMin, YMax, ZMin, ZMax };
const char* face_name(int face);

struct FaceCondition {
  enum class Kind {
    NoSlip,    // half-way bounce-back wall at rest
    Velocity,  // half-way bounce-back with momentum correction: wall velocity `velocity`
    Outflow,   // anti-bounce-back at fixed density `density` (pressure outlet)
    Periodic   // the axis is periodic (set by Params::periodic)
  };
  Kind kind = Kind::NoSlip;
  std::array<double, 3> velocity{0, 0, 0};
  double density = 1.0;
};

// Inclusive global cell box, 1-based.
struct CellBox3 {
  std::array<int, 3> lo{1, 1, 1}, hi{0, 0, 0};
  std::uint16_t flag = 256;  // obstacles: the flag its cells carry in the flag field (NOSLIP by default)
  bool contains(int x, int y, int z) const {
    return x >= lo[0] && x <= hi[0] && y >= lo[1] && y <= hi[1] && z >= lo[2] && z <= hi[2];
  }
};

// The solver's flag field (waLBerla's FlagField: bit flags, one entry per allocated cell): interior
// cells are FLUID or NOSLIP (an obstacle); ghost cells carry their face's condition. lbm-mini tells
// povstream these bits by name (kFlagNames, povstream_name_flag), so a CellField's `value NoSlip`
// selects its obstacles whatever povstream's built-in values are.
enum Flag : std::uint16_t { FLUID = 1, NOSLIP = 256, VELOCITY = 512, INFLOW = 1024, OUTFLOW = 2048 };

// lbm-mini's names of its flags (several names for one flag are aliases): what it declares to povstream
// and what an obstacle's `flag` key reads.
struct FlagName {
  const char* name;
  std::uint16_t bits;
};
inline constexpr FlagName kFlagNames[] = {
    {"Fluid", FLUID},       {"NoSlip", NOSLIP},       {"Solid", NOSLIP},  {"Obstacle", NOSLIP},
    {"Velocity", VELOCITY}, {"MovingWall", VELOCITY}, {"Inflow", INFLOW}, {"Outflow", OUTFLOW}};

// A ball of obstacle cells: cell (x, y, z) (covering [x-1, x] etc.) is solid if its centre lies within
// `radius` of `center` (lattice coordinates).
struct Sphere {
  std::array<double, 3> center{0, 0, 0};
  double radius = 0;
  CellBox3 within{{1, 1, 1}, {0x7fffffff, 0x7fffffff, 0x7fffffff}};  // only cells in here become solid
};

struct Params {
  std::array<int, 3> domain{10, 10, 10};
  Collision collision = Collision::TRT;
  double tau = 0.8;           // (tau+ for TRT)
  double magic = 3.0 / 16.0;  // TRT Lambda = (tau+ - 1/2)(tau- - 1/2)
  std::array<double, 3> force{0, 0, 0};
  std::array<bool, 3> periodic{false, false, false};
  std::array<FaceCondition, 6> faces{};  // ignored (periodic) on periodic axes
  std::vector<CellBox3> obstacles;
  std::vector<Sphere> spheres;  // further obstacle cells (a porous medium)
  double initial_density = 1.0;
  std::array<double, 3> initial_velocity{0, 0, 0};
  double max_velocity = 0.3;  // instability threshold for |u|

  double viscosity() const { return (tau - 0.5) / 3.0; }
  static double tau_from_viscosity(double nu) { return 3.0 * nu + 0.5; }
  // Throws std::invalid_argument with a message naming the offending parameter.
  void validate() const;
};

struct Instability {
  std::int64_t step = 0;
  std::array<int, 3> cell{0, 0, 0};  // global, 1-based
  double density = 0, speed = 0;     // rho and |u| there
  std::string what;                  // "|u| = 0.31 > 0.3" or "rho = nan" ...
  std::string message() const;       // one line, with step, cell, value
};

struct Diagnostics {
  double mass = 0;                          // sum of rho over fluid cells, all ranks
  double max_speed = 0;                     // max |u| over fluid cells, all ranks
  double min_density = 0, max_density = 0;  // over fluid cells, all ranks
  std::int64_t fluid_cells = 0;
};

class Solver;

// A boundary that moves through the lattice (moving_sphere.hpp). Solver::step() calls before_sweep()
// after the halo exchange and the static boundaries, with the post-collision populations `src` (it writes
// the values the fluid pulls from its cells, as the static rules do), and after_sweep() with the new
// post-collision populations `dst`, before they become `src`.
class MovingBoundary {
 public:
  virtual ~MovingBoundary() = default;
  virtual void before_sweep(double* src) = 0;
  virtual void after_sweep(double* dst) = 0;
};

class Solver {
 public:
  using L = D3Q19;
  // Collective: every rank of `comm` constructs its block. Throws std::invalid_argument on bad params.
  Solver(const Params& params, Comm& comm);

  // One time step: halo exchange, boundaries, fused stream-collide sweep.
  void step();
  std::int64_t time_step() const { return step_; }

  // Fills density() and velocity() from the current populations (rho, and u including the half force
  // term). Obstacle cells get rho = initial density and u = 0; ghost cells are left at 0.
  void compute_macroscopic();
  // Allocation layout of comm.block(): rho one value per cell, u three interleaved values per cell.
  const std::vector<double>& density() const { return rho_; }
  const std::vector<double>& velocity() const { return u_; }

  // Collective: mass and max |u| from the last compute_macroscopic().
  Diagnostics diagnostics() const;
  // Collective: checks the last compute_macroscopic() for NaN/inf or |u| > max_velocity. Reports the
  // offending cell with the smallest global index (x fastest), identical on every rank.
  std::optional<Instability> check() const;

  // Collective; rank 0 gets the whole domain (x fastest; u with 3 interleaved components).
  std::vector<double> gather_density() const { return comm_.gather(rho_.data(), 1); }
  std::vector<double> gather_velocity() const { return comm_.gather(u_.data(), 3); }

  const Params& params() const { return params_; }
  const Comm& comm() const { return comm_; }
  const BlockGeometry& block() const { return comm_.block(); }
  double omega_plus() const { return omega_plus_; }
  double omega_minus() const { return omega_minus_; }
  // Is global cell (x, y, z) (1-based; periodic axes wrapped) an obstacle cell?
  bool is_obstacle(int x, int y, int z) const;
  // The flag field in the allocation layout of comm.block() (Flag values; one ghost layer).
  const std::vector<std::uint16_t>& flags() const { return flags_; }
  // Obstacle cells of the whole domain.
  std::int64_t obstacle_cells() const { return obstacle_cells_; }
  std::int64_t boundary_links() const { return std::int64_t(links_.size()); }

  // Moving boundaries (not owned; each must outlive the steps it takes part in), called in order.
  void add_moving_boundary(MovingBoundary* boundary) { moving_.push_back(boundary); }
  // Cells covered by a moving boundary (allocation index, ghosts included): they count as obstacle
  // cells in the macroscopic fields, diagnostics and check, and carry flag VELOCITY (MOVING_WALL) in the
  // flag field. Only cells of the static fluid may be covered.
  void set_covered(std::ptrdiff_t cell, bool covered);
  bool covered(std::ptrdiff_t cell) const { return !covered_.empty() && covered_[std::size_t(cell)]; }
  // An interior cell of the static geometry's fluid (walls and obstacle boxes excluded).
  bool static_fluid(std::ptrdiff_t cell) const { return fluid_[std::size_t(cell)] != 0; }
  // Allocation offset of the neighbour along c_q.
  std::ptrdiff_t offset(int q) const { return offset_[std::size_t(q)]; }
  // Changes the body force density from the next step on (e.g. a momentum balance in a periodic box).
  void set_force(const std::array<double, 3>& force) { params_.force = force; }

  // Direct access for tests: the current (post-collision) populations, SoA.
  std::vector<double>& populations() { return src_; }

  // Equilibrium population q.
  static double equilibrium(int q, double rho, double ux, double uy, double uz);

 private:
  struct Link {
    std::ptrdiff_t cell;  // fluid cell x (allocation index)
    std::int32_t q;       // direction; the value is written into src at x - c_q
    std::int32_t rule;    // index into rules_
  };
  struct Rule {
    FaceCondition::Kind kind;
    std::array<double, 3> velocity;
    double density;
  };
  struct Run {
    std::ptrdiff_t begin, end;  // [begin, end) allocation indices of consecutive fluid cells in a row
  };

  void build_geometry();
  void apply_boundaries();
  template <bool Forced>
  void sweep();

  Params params_;
  Comm& comm_;
  double omega_plus_ = 1, omega_minus_ = 1;
  std::int64_t step_ = 0;
  std::vector<double> src_, dst_;
  std::vector<double> rho_, u_;
  std::vector<unsigned char> fluid_;  // per allocated cell: 1 = fluid interior cell
  std::vector<std::uint16_t> solid_;  // per global cell (x fastest): 0 fluid, else the obstacle's flag
  std::vector<std::uint16_t> flags_;  // per allocated cell: Flag bits
  std::int64_t obstacle_cells_ = 0;
  std::vector<Run> runs_;
  std::vector<Link> links_;
  std::vector<Rule> rules_;
  std::array<std::ptrdiff_t, 19> offset_{};  // allocation offset of c_q
  std::vector<MovingBoundary*> moving_;
  std::vector<unsigned char> covered_;       // per allocated cell, empty until a cell is covered
  std::vector<std::uint16_t> static_flags_;  // flags_ before any cell was covered
  bool live(std::ptrdiff_t x) const { return fluid_[std::size_t(x)] && !covered(x); }
};

}  // namespace povstream::lbm
