// Validation of the lbm-mini core against analytic solutions and conservation laws. Every test runs on
// MPI_COMM_WORLD, so the same binary checks the serial and (under mpiexec -n 3) the decomposed solver.
#include <gtest/gtest.h>
#include <mpi.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>

#include "povstream/lbm/comm.hpp"
#include "povstream/lbm/solver.hpp"

using namespace povstream::lbm;
using L = D3Q19;
using K = FaceCondition::Kind;

namespace {

int world_rank() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

void note(const char* fmt, double a, double b = 0) {
  if (world_rank() == 0) {
    std::printf("[   NOTE   ] ");
    std::printf(fmt, a, b);
    std::printf("\n");
  }
}

// A deterministic pseudo-random number in [-1, 1) from a global cell and a salt.
double hash01(int x, int y, int z, int salt) {
  std::uint64_t h = 1469598103934665603ull;
  for (int v : {x, y, z, salt}) {
    h ^= std::uint64_t(std::uint32_t(v));
    h *= 1099511628211ull;
    h ^= h >> 29;
  }
  return double(h >> 11) / double(1ull << 52) - 1.0;
}

// Sets every interior cell to an equilibrium with a random density and velocity, the same for any
// decomposition (a function of the global cell only).
void randomize(Solver& s, double drho, double du) {
  const BlockGeometry& b = s.block();
  auto& f = s.populations();
  for (int k = 1; k <= b.n[2]; ++k)
    for (int j = 1; j <= b.n[1]; ++j)
      for (int i = 1; i <= b.n[0]; ++i) {
        const int g[3] = {b.to_global(0, i), b.to_global(1, j), b.to_global(2, k)};
        const double rho = 1.0 + drho * hash01(g[0], g[1], g[2], 0);
        const double u[3] = {du * hash01(g[0], g[1], g[2], 1), du * hash01(g[0], g[1], g[2], 2),
                             du * hash01(g[0], g[1], g[2], 3)};
        for (int q = 0; q < L::Q; ++q)
          f[q * b.cells + b.index(i, j, k)] = Solver::equilibrium(q, rho, u[0], u[1], u[2]);
      }
  s.compute_macroscopic();
}

struct PoiseuilleResult {
  double max_rel_error = 0;  // max |u - u_exact| / u_exact_max over the channel
  double max_cross = 0;      // max |u_x|, |u_z|
  double rho_spread = 0;     // max |rho - 1|
  std::int64_t steps = 0;
};

// Plane Poiseuille: walls at xmin/xmax (half-way: x = 0.5 and H + 0.5), force F along y, y and z periodic.
PoiseuilleResult poiseuille(Collision c, double tau, int H, double F, std::int64_t max_steps) {
  Params p;
  p.domain = {H, 3, 2};
  p.collision = c;
  p.tau = tau;
  p.force = {0, F, 0};
  p.periodic = {false, true, true};
  Comm comm(MPI_COMM_WORLD, p.domain, p.periodic);
  Solver s(p, comm);
  // Run to steady state: until u changes by less than 1e-13 u_max per 200 steps, at most max_steps.
  const double umax = F / (2 * p.viscosity()) * (H / 2.0) * (H / 2.0);
  std::vector<double> last;
  PoiseuilleResult r;
  for (std::int64_t n = 1; n <= max_steps; ++n) {
    s.step();
    if (n % 200 == 0) {
      s.compute_macroscopic();
      double change = 0;
      const auto& u = s.velocity();
      if (!last.empty())
        for (std::size_t i = 0; i < u.size(); ++i) change = std::max(change, std::fabs(u[i] - last[i]));
      last = u;
      r.steps = n;
      if (comm.max(change) < 1e-13 * umax && n >= 400) break;
    }
  }
  s.compute_macroscopic();
  const auto u = s.gather_velocity();
  const auto rho = s.gather_density();
  double err = 0, cross = 0, spread = 0;
  if (comm.rank() == 0) {
    const double nu = p.viscosity();
    for (int z = 0; z < 2; ++z)
      for (int y = 0; y < 3; ++y)
        for (int x = 1; x <= H; ++x) {
          const std::size_t g = std::size_t(x - 1) + std::size_t(H) * (y + 3 * z);
          const double exact = F / (2 * nu) * (x - 0.5) * (H + 0.5 - x);
          err = std::max(err, std::fabs(u[3 * g + 1] - exact) / umax);
          cross = std::max({cross, std::fabs(u[3 * g]), std::fabs(u[3 * g + 2])});
          spread = std::max(spread, std::fabs(rho[g] - 1.0));
        }
  }
  double v[3] = {err, cross, spread};
  MPI_Bcast(v, 3, MPI_DOUBLE, 0, MPI_COMM_WORLD);
  r.max_rel_error = v[0];
  r.max_cross = v[1];
  r.rho_spread = v[2];
  return r;
}

}  // namespace

// TRT with Lambda = 3/16 puts the half-way bounce-back wall exactly half-way: the parabola is exact for
// any tau, to round-off.
TEST(Poiseuille, TrtMagicIsExactForAnyTau) {
  for (double tau : {0.7, 1.0, 2.0}) {
    const auto r = poiseuille(Collision::TRT, tau, 16, 1e-5, 40000);
    note("TRT tau %.2f: max relative error %.3e", tau, r.max_rel_error);
    note("   (steps %.0f, rho spread %.2e)", double(r.steps), r.rho_spread);
    EXPECT_LT(r.max_rel_error, 1e-10) << "tau " << tau;
    EXPECT_LT(r.max_cross, 1e-14);  // round-off only
  }
}

// BGK is TRT with Lambda = (tau - 1/2)^2: its wall slip grows with tau; exact only at tau = 1/2 + sqrt(3/16).
TEST(Poiseuille, BgkErrorDependsOnTau) {
  const double magic_tau = 0.5 + std::sqrt(3.0 / 16.0);
  const auto exact = poiseuille(Collision::BGK, magic_tau, 16, 1e-5, 40000);
  note("BGK tau %.4f (Lambda 3/16): max relative error %.3e", magic_tau, exact.max_rel_error);
  EXPECT_LT(exact.max_rel_error, 1e-10);
  const auto r08 = poiseuille(Collision::BGK, 0.8, 16, 1e-5, 40000);
  const auto r15 = poiseuille(Collision::BGK, 1.5, 16, 1e-5, 40000);
  note("BGK tau 0.8: max relative error %.3e", r08.max_rel_error);
  note("BGK tau 1.5: max relative error %.3e", r15.max_rel_error);
  // Half-way BB with BGK: u_num - u_exact = const = F (16 Lambda - 3) / (24 nu)... relative to u_max:
  // (16 Lambda - 3) / (3 H^2) with Lambda = (tau - 1/2)^2.
  auto predicted = [](double tau, int H) {
    const double lam = (tau - 0.5) * (tau - 0.5);
    return std::fabs(16 * lam - 3) / (3.0 * H * H);
  };
  EXPECT_NEAR(r08.max_rel_error, predicted(0.8, 16), 0.02 * predicted(0.8, 16));
  EXPECT_NEAR(r15.max_rel_error, predicted(1.5, 16), 0.02 * predicted(1.5, 16));
  EXPECT_GT(r15.max_rel_error, r08.max_rel_error);
}

TEST(Mass, PeriodicBoxConservesMass) {
  for (Collision c : {Collision::TRT, Collision::BGK}) {
    Params p;
    p.domain = {12, 10, 8};
    p.collision = c;
    p.tau = 0.6;
    p.periodic = {true, true, true};
    p.force = {1e-6, -2e-6, 0};
    Comm comm(MPI_COMM_WORLD, p.domain, p.periodic);
    Solver s(p, comm);
    randomize(s, 0.01, 0.02);
    const double m0 = s.diagnostics().mass;
    double worst = 0;
    for (int n = 1; n <= 3000; ++n) {
      s.step();
      if (n % 500 == 0) {
        s.compute_macroscopic();
        worst = std::max(worst, std::fabs(s.diagnostics().mass - m0) / m0);
      }
    }
    note(c == Collision::TRT ? "periodic box, TRT: max relative mass drift %.3e"
                             : "periodic box, BGK: max relative mass drift %.3e",
         worst);
    EXPECT_LE(worst, 1e-12);
  }
}

TEST(Mass, ClosedBoxWithObstacleConservesMass) {
  Params p;
  p.domain = {14, 12, 10};
  p.tau = 0.7;
  p.force = {2e-6, 1e-6, -1e-6};
  p.obstacles.push_back({{4, 5, 3}, {7, 8, 6}});
  p.obstacles.push_back({{10, 1, 1}, {14, 2, 10}});  // touching walls
  Comm comm(MPI_COMM_WORLD, p.domain, p.periodic);
  Solver s(p, comm);
  randomize(s, 0.01, 0.02);
  const double m0 = s.diagnostics().mass;
  double worst = 0;
  for (int n = 1; n <= 3000; ++n) {
    s.step();
    if (n % 500 == 0) {
      s.compute_macroscopic();
      worst = std::max(worst, std::fabs(s.diagnostics().mass - m0) / m0);
    }
  }
  note("closed box with obstacles: max relative mass drift %.3e", worst);
  EXPECT_LE(worst, 1e-12);
}

// Velocity inflow (bounce-back with momentum correction) at ymin, pressure outlet at ymax, walls in x,
// periodic z: at steady state the flux through every y plane is the same, and downstream the profile
// is the plane Poiseuille parabola with walls half-way.
TEST(Channel, VelocityInflowDevelopsIntoPoiseuille) {
  const int W = 12, Ylen = 48;
  const double uin = 0.01;
  Params p;
  p.domain = {W, Ylen, 2};
  p.tau = 1.0;
  p.periodic = {false, false, true};
  p.faces[YMin] = {K::Velocity, {0, uin, 0}, 1.0};
  p.faces[YMax] = {K::Outflow, {0, 0, 0}, 1.0};
  Comm comm(MPI_COMM_WORLD, p.domain, p.periodic);
  Solver s(p, comm);
  for (int n = 0; n < 6000; ++n) s.step();
  s.compute_macroscopic();
  const auto u = s.gather_velocity();
  const auto rho = s.gather_density();
  if (comm.rank() != 0) return;
  auto at = [&](int x, int y) { return std::size_t(x - 1) + std::size_t(W) * (y - 1); };
  // Mass injected per step: rho0 * u_in per inflow cell, less 1/6 at the two cells next to the walls
  // (their diagonal link towards the wall corner is no-slip).
  const double injected = uin * (W - 2.0 / 6.0);
  double fmin = 1e9, fmax = -1e9;
  for (int y = 2; y <= Ylen - 1; ++y) {
    double flux = 0;
    for (int x = 1; x <= W; ++x) flux += rho[at(x, y)] * u[3 * at(x, y) + 1];
    fmin = std::min(fmin, flux);
    fmax = std::max(fmax, flux);
  }
  note("channel: plane flux %.6e .. %.6e", fmin, fmax);
  note("         injected %.6e", injected);
  EXPECT_LT((fmax - fmin) / injected, 2e-3);
  EXPECT_NEAR(fmin / injected, 1.0, 3e-3);
  // Developed profile at y = 3/4 of the length against the parabola with walls half-way, its amplitude
  // fitted to the same cell sum (the cell-centre sum of a parabola differs from its integral by the
  // midpoint-rule term 1/(2 W^2), which is not an error of the solver).
  const int y = 3 * Ylen / 4;
  double sum_u = 0, sum_shape = 0;
  for (int x = 1; x <= W; ++x) {
    sum_u += u[3 * at(x, y) + 1];
    sum_shape += (x - 0.5) * (W + 0.5 - x);
  }
  const double A = sum_u / sum_shape, umax = A * W * W / 4;
  double err = 0;
  for (int x = 1; x <= W; ++x)
    err = std::max(err, std::fabs(u[3 * at(x, y) + 1] - A * (x - 0.5) * (W + 0.5 - x)) / umax);
  note("channel: developed profile vs parabola, max relative error %.3e", err);
  EXPECT_LT(err, 5e-4);
}

// Same fields, bit for bit, whatever the decomposition: the world communicator against one block per
// rank on MPI_COMM_SELF, and against every layout the rank count allows.
TEST(Decomposition, BitwiseIdenticalToSerial) {
  struct Case {
    const char* name;
    Params p;
    bool random;
  };
  std::vector<Case> cases;
  {
    Params p;
    p.domain = {9, 14, 7};
    p.tau = 0.9;
    p.faces[YMin] = {K::Velocity, {0.001, 0.02, 0}, 1.0};
    p.faces[YMax] = {K::Outflow, {0, 0, 0}, 1.0};
    p.faces[XMax] = {K::Outflow, {0, 0, 0}, 1.01};
    p.obstacles.push_back({{3, 5, 2}, {6, 8, 5}});
    p.obstacles.push_back({{1, 10, 1}, {9, 10, 2}});
    cases.push_back({"inflow/outflow/obstacles TRT", p, false});
    p.collision = Collision::BGK;
    p.force = {1e-5, 0, -1e-5};
    cases.push_back({"same, BGK + force", p, true});
  }
  {
    Params p;
    p.domain = {8, 7, 9};
    p.tau = 0.7;
    p.periodic = {true, true, true};
    p.force = {1e-5, 2e-5, 0};
    p.obstacles.push_back({{7, 6, 8}, {8, 7, 9}});  // at the periodic seam
    cases.push_back({"fully periodic + force", p, true});
  }
  {
    Params p;
    p.domain = {6, 9, 8};
    p.tau = 0.8;
    p.periodic = {true, false, false};
    p.faces[ZMin] = {K::Velocity, {0, 0.005, 0.01}, 1.0};
    p.faces[ZMax] = {K::Outflow, {0, 0, 0}, 1.0};
    p.faces[YMin] = {K::Outflow, {0, 0, 0}, 1.0};
    cases.push_back({"periodic x, inflow z, outflows", p, true});
  }
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  for (const Case& c : cases) {
    const int steps = 150;
    Comm self(MPI_COMM_SELF, c.p.domain, c.p.periodic);
    Solver serial(c.p, self);
    if (c.random) randomize(serial, 0.01, 0.02);
    for (int n = 0; n < steps; ++n) serial.step();
    serial.compute_macroscopic();
    const auto rho1 = serial.gather_density(), u1 = serial.gather_velocity();

    std::vector<std::array<int, 3>> layouts = {{0, 0, 0}, {size, 1, 1}, {1, size, 1}, {1, 1, size}};
    for (const auto& dims : layouts) {
      bool fits = true;
      for (int a = 0; a < 3; ++a) fits = fits && dims[a] <= c.p.domain[a];
      if (!fits) continue;
      Comm comm(MPI_COMM_WORLD, c.p.domain, c.p.periodic, dims);
      Solver par(c.p, comm);
      if (c.random) randomize(par, 0.01, 0.02);
      for (int n = 0; n < steps; ++n) par.step();
      par.compute_macroscopic();
      const auto rho = par.gather_density(), u = par.gather_velocity();
      if (comm.rank() == 0) {
        ASSERT_EQ(rho.size(), rho1.size());
        std::size_t diff = 0;
        for (std::size_t i = 0; i < rho.size(); ++i) diff += std::memcmp(&rho[i], &rho1[i], 8) != 0;
        for (std::size_t i = 0; i < u.size(); ++i) diff += std::memcmp(&u[i], &u1[i], 8) != 0;
        EXPECT_EQ(diff, 0u) << c.name << " on " << comm.dims()[0] << "x" << comm.dims()[1] << "x"
                            << comm.dims()[2];
        double umax = 0;
        for (double v : u) umax = std::max(umax, std::fabs(v));
        EXPECT_GT(umax, 1e-4) << c.name << ": the case should have some flow";
      }
    }
  }
}

TEST(Instability, CheckReportsTheFirstBadCell) {
  Params p;
  p.domain = {10, 6, 5};
  Comm comm(MPI_COMM_WORLD, p.domain, p.periodic);
  Solver s(p, comm);
  EXPECT_FALSE(s.check().has_value());
  // Poison (7,3,4) with NaN, then also (2,2,4) with a large velocity: the smaller global index (x fastest)
  // wins.
  const BlockGeometry& b = s.block();
  auto poke = [&](int gx, int gy, int gz, double value, int q) {
    const int i = gx - b.lo[0] + 1, j = gy - b.lo[1] + 1, k = gz - b.lo[2] + 1;
    if (i < 1 || i > b.n[0] || j < 1 || j > b.n[1] || k < 1 || k > b.n[2]) return;
    s.populations()[q * b.cells + b.index(i, j, k)] = value;
  };
  poke(7, 3, 4, std::numeric_limits<double>::quiet_NaN(), 5);
  s.compute_macroscopic();
  auto bad = s.check();
  ASSERT_TRUE(bad.has_value());
  EXPECT_EQ(bad->cell, (std::array<int, 3>{7, 3, 4}));
  EXPECT_NE(bad->message().find("instability at step 0 in cell <7,3,4>: rho = nan"), std::string::npos)
      << bad->message();
  poke(2, 2, 4, 0.5, 1);  // +x population: |u| ~ 0.35, and (2,2,4) comes before (7,3,4)
  s.compute_macroscopic();
  bad = s.check();
  ASSERT_TRUE(bad.has_value());
  EXPECT_EQ(bad->cell, (std::array<int, 3>{2, 2, 4}));
  EXPECT_NE(bad->message().find("|u| = "), std::string::npos) << bad->message();
  EXPECT_NE(bad->message().find("> 0.3"), std::string::npos) << bad->message();
}

TEST(Params, Validation) {
  Params p;
  p.tau = 0.5;
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p.tau = 0.8;
  p.obstacles.push_back({{1, 1, 1}, {11, 2, 2}});
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p.obstacles.clear();
  p.faces[XMin].kind = K::Periodic;
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p.periodic[0] = true;
  EXPECT_NO_THROW(p.validate());
}

namespace {

// The flag field: obstacle cells (boxes and spheres) NOSLIP, the others FLUID, ghost cells their face's
// condition; the same for any decomposition.
TEST(FlagField, ObstaclesSpheresAndFaces) {
  Params p;
  p.domain = {12, 10, 6};
  p.faces[YMin].kind = K::Velocity;
  p.faces[YMax].kind = K::Outflow;
  p.obstacles.push_back({{2, 2, 2}, {3, 4, 5}});
  p.obstacles.push_back({{10, 9, 6}, {11, 9, 6}, VELOCITY});  // given as a moving wall
  Sphere s;
  s.center = {8, 6, 3};
  s.radius = 2;
  p.spheres.push_back(s);
  Comm comm(MPI_COMM_WORLD, p.domain, p.periodic);
  Solver solver(p, comm);
  const BlockGeometry& b = solver.block();
  std::int64_t solid = 0, fluid = 0;
  for (int k = 0; k <= b.n[2] + 1; ++k)
    for (int j = 0; j <= b.n[1] + 1; ++j)
      for (int i = 0; i <= b.n[0] + 1; ++i) {
        const int g[3] = {b.to_global(0, i), b.to_global(1, j), b.to_global(2, k)};
        const std::uint16_t f = solver.flags()[std::size_t(b.index(i, j, k))];
        const bool inside = g[0] >= 1 && g[0] <= 12 && g[1] >= 1 && g[1] <= 10 && g[2] >= 1 && g[2] <= 6;
        if (!inside) {
          if (g[0] >= 1 && g[0] <= 12 && g[2] >= 1 && g[2] <= 6 && g[1] == 0) EXPECT_EQ(f, VELOCITY);
          if (g[0] >= 1 && g[0] <= 12 && g[2] >= 1 && g[2] <= 6 && g[1] == 11) EXPECT_EQ(f, OUTFLOW);
          continue;
        }
        const bool box = g[0] >= 2 && g[0] <= 3 && g[1] >= 2 && g[1] <= 4 && g[2] >= 2 && g[2] <= 5;
        const double dx = g[0] - 0.5 - 8, dy = g[1] - 0.5 - 6, dz = g[2] - 0.5 - 3;
        const bool ball = dx * dx + dy * dy + dz * dz <= 4;
        const bool moving = g[0] >= 10 && g[0] <= 11 && g[1] == 9 && g[2] == 6;
        EXPECT_EQ(f, moving ? VELOCITY : box || ball ? NOSLIP : FLUID) << g[0] << "," << g[1] << "," << g[2];
        EXPECT_EQ(solver.is_obstacle(g[0], g[1], g[2]), box || ball || moving);
        const bool own = i >= 1 && i <= b.n[0] && j >= 1 && j <= b.n[1] && k >= 1 && k <= b.n[2];
        if (own) (f == FLUID ? fluid : solid) += 1;  // ghosts inside the domain are a neighbour's
      }
  std::int64_t total[2] = {solid, fluid}, all[2];
  MPI_Allreduce(total, all, 2, MPI_INT64_T, MPI_SUM, MPI_COMM_WORLD);
  EXPECT_EQ(all[0], solver.obstacle_cells());
  EXPECT_EQ(all[0] + all[1], 12 * 10 * 6);
  EXPECT_EQ(all[0], 2 * 3 * 4 + 32 + 2);  // a radius-2 ball centred on a cell corner covers 32 cell centres
}

}  // namespace
