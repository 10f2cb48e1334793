// The free-surface solver (breaking dam): mass conservation, a closed interface layer, a pool at rest,
// the dam front against the Martin & Moyce experiment, and the same fields bit for bit on any
// decomposition. Every test runs on MPI_COMM_WORLD (1 and 3 ranks in ctest).
#include "povstream/lbm/free_surface.hpp"

#include <gtest/gtest.h>
#include <mpi.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <utility>
#include <vector>

#include "povstream/lbm/comm.hpp"

using namespace povstream::lbm;
using L = D3Q19;

namespace {

int world_rank() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

int world_size() {
  int s = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &s);
  return s;
}

void note(const char* fmt, double a, double b = 0, double c = 0) {
  if (world_rank() == 0) {
    std::printf("[   NOTE   ] ");
    std::printf(fmt, a, b, c);
    std::printf("\n");
    std::fflush(stdout);
  }
}

// A small breaking dam: a column in the x = 1, y = 1 corner of a closed box, gravity along -z.
FreeSurfaceParams small_dam(std::array<int, 3> domain = {32, 12, 24}) {
  FreeSurfaceParams p;
  p.domain = domain;
  p.tau = 0.55;
  p.gravity = {0, 0, -2e-4};
  p.liquid.push_back({{1, 1, 1}, {10, 8, 16}});
  return p;
}

// No gas cell has a liquid neighbour (rank 0 checks the gathered types; other ranks return true).
bool layer_closed(const std::vector<double>& t, const std::array<int, 3>& N, std::string& where) {
  for (int z = 0; z < N[2]; ++z)
    for (int y = 0; y < N[1]; ++y)
      for (int x = 0; x < N[0]; ++x) {
        if (t[(std::size_t(z) * N[1] + y) * N[0] + x] != LIQUID) continue;
        for (int q = 1; q < L::Q; ++q) {
          const int a = x + L::cx[q], b = y + L::cy[q], c = z + L::cz[q];
          if (a < 0 || b < 0 || c < 0 || a >= N[0] || b >= N[1] || c >= N[2]) continue;
          if (t[(std::size_t(c) * N[1] + b) * N[0] + a] == GAS) {
            where = "liquid <" + std::to_string(x + 1) + "," + std::to_string(y + 1) + "," +
                    std::to_string(z + 1) + "> next to gas";
            return false;
          }
        }
      }
  return true;
}

}  // namespace

TEST(FreeSurface, InitialStateIsTheLiquidBoxes) {
  FreeSurfaceParams p = small_dam();
  Comm comm(MPI_COMM_WORLD, p.domain, p.periodic);
  FreeSurfaceSolver s(p, comm);
  const auto d = s.diagnostics();
  EXPECT_DOUBLE_EQ(d.mass, 10.0 * 8 * 16);
  EXPECT_DOUBLE_EQ(d.volume, 10.0 * 8 * 16);
  // The interface layer: the box's faces that touch gas (x = 10, y = 8, z = 16), the rest liquid.
  EXPECT_EQ(d.liquid_cells, 9 * 7 * 15);
  EXPECT_EQ(d.interface_cells, 10 * 8 * 16 - 9 * 7 * 15);
}

TEST(FreeSurface, BreakingDamConservesMassAndKeepsTheLayerClosed) {
  FreeSurfaceParams p = small_dam();
  Comm comm(MPI_COMM_WORLD, p.domain, p.periodic);
  FreeSurfaceSolver s(p, comm);
  const double m0 = s.diagnostics().mass;
  double worst = 0;
  std::string where;
  bool closed = true;
  const int steps = 1500;
  for (int t = 1; t <= steps; ++t) {
    s.step();
    if (t % 50 == 0) {
      const auto d = s.diagnostics();
      worst = std::max(worst, std::fabs(d.mass + d.mass_lost - m0) / m0);
      const auto types = s.gather_types();
      if (world_rank() == 0 && closed) closed = layer_closed(types, p.domain, where);
      ASSERT_FALSE(s.check().has_value()) << s.check()->message();
    }
  }
  const auto d = s.diagnostics();
  note("dam 32x12x24, %g steps: relative mass drift (with lost mass added back) %.3g", steps, worst);
  note("mass lost in conversions without interface neighbours, relative: %.3g; max |u| %.4g",
       std::fabs(d.mass_lost) / m0, d.max_speed);
  note("relative drift of the mass the cells hold: %.3g", std::fabs(d.mass - m0) / m0);
  EXPECT_LT(worst, 1e-12);
  EXPECT_LT(std::fabs(d.mass - m0) / m0, 1e-4);
  EXPECT_TRUE(closed) << where;
  EXPECT_GT(d.max_speed, 0.005);  // it is still moving
  EXPECT_LT(d.max_speed, 0.1);    // no cell in free fall (a stray cell would reach g t = 0.3)
}

TEST(FreeSurface, PoolAtRestStaysAtRest) {
  FreeSurfaceParams p;
  p.domain = {12, 10, 20};
  p.tau = 0.8;
  p.gravity = {0, 0, -1e-4};
  p.liquid.push_back({{1, 1, 1}, {12, 10, 8}});
  Comm comm(MPI_COMM_WORLD, p.domain, p.periodic);
  FreeSurfaceSolver s(p, comm);
  for (int t = 0; t < 2000; ++t) s.step();
  const auto d = s.diagnostics();
  note("pool at rest after 2000 steps: max |u| %.3g, volume %.8g of 960", d.max_speed, d.volume);
  // Not exactly at rest: the interface cells at the top that fill and empty again by round-off keep a
  // little noise (the free fall of one step, g, is the scale).
  EXPECT_LT(d.max_speed, 10 * std::fabs(p.gravity[2]));
  // The fill levels count volume at the cells' density: the hydrostatic compression (rho up to
  // 1 + 3 g h at the bottom) takes about 960 * 3 g h / 2 = 1.2 cells of it.
  EXPECT_NEAR(d.volume, 960.0 * (1 - 1.5e-4 * 8), 0.2);
  const auto fill = s.gather_fill_levels();
  if (world_rank() == 0) {
    // The level is flat: every column holds the same height of liquid to 2 % of a cell.
    const auto& N = p.domain;
    for (int y = 0; y < N[1]; ++y)
      for (int x = 0; x < N[0]; ++x) {
        double h = 0, h0 = 0;
        for (int z = 0; z < N[2]; ++z) {
          h += fill[(std::size_t(z) * N[1] + y) * N[0] + x];
          h0 += fill[std::size_t(z) * N[1] * N[0]];
        }
        EXPECT_NEAR(h, h0, 0.02) << "column " << x + 1 << "," << y + 1;
        EXPECT_NEAR(h, 8.0, 0.1) << "column " << x + 1 << "," << y + 1;
      }
  }
}

// The same run on every layout the world's ranks allow gives the fields of one rank, bit for bit.
TEST(FreeSurface, DecompositionIndependentBitForBit) {
  FreeSurfaceParams p = small_dam({24, 9, 18});
  p.liquid = {{{1, 1, 1}, {8, 6, 12}}};
  const int steps = 400;
  std::vector<double> ref_rho, ref_fill, ref_u, ref_types;
  if (world_rank() == 0) {
    Comm one(MPI_COMM_SELF, p.domain, p.periodic);
    FreeSurfaceSolver s(p, one);
    for (int t = 0; t < steps; ++t) s.step();
    ref_rho = s.gather_density();
    ref_u = s.gather_velocity();
    ref_fill = s.gather_fill_levels();
    ref_types = s.gather_types();
  }
  const int n = world_size();
  std::vector<std::array<int, 3>> layouts = {{0, 0, 0}};
  if (n > 1) layouts = {{n, 1, 1}, {1, n, 1}, {1, 1, n}};
  for (const auto& dims : layouts) {
    Comm comm(MPI_COMM_WORLD, p.domain, p.periodic, dims);
    FreeSurfaceSolver s(p, comm);
    for (int t = 0; t < steps; ++t) s.step();
    const auto rho = s.gather_density();
    const auto u = s.gather_velocity();
    const auto fill = s.gather_fill_levels();
    const auto types = s.gather_types();
    if (world_rank() == 0) {
      const std::string layout = std::to_string(comm.dims()[0]) + "x" + std::to_string(comm.dims()[1]) + "x" +
                                 std::to_string(comm.dims()[2]);
      ASSERT_EQ(rho.size(), ref_rho.size());
      EXPECT_EQ(std::memcmp(types.data(), ref_types.data(), types.size() * sizeof(double)), 0) << layout;
      EXPECT_EQ(std::memcmp(fill.data(), ref_fill.data(), fill.size() * sizeof(double)), 0) << layout;
      EXPECT_EQ(std::memcmp(rho.data(), ref_rho.data(), rho.size() * sizeof(double)), 0) << layout;
      EXPECT_EQ(std::memcmp(u.data(), ref_u.data(), u.size() * sizeof(double)), 0) << layout;
    }
  }
}

TEST(FreeSurface, PeriodicAxisAcrossTheDam) {
  // y periodic: a 2D dam; mass conserved and the layer closed across the periodic border.
  FreeSurfaceParams p = small_dam({28, 6, 20});
  p.periodic = {false, true, false};
  p.liquid = {{{1, 1, 1}, {8, 6, 14}}};
  Comm comm(MPI_COMM_WORLD, p.domain, p.periodic);
  FreeSurfaceSolver s(p, comm);
  const double m0 = s.diagnostics().mass;
  for (int t = 0; t < 600; ++t) s.step();
  const auto d = s.diagnostics();
  EXPECT_LT(std::fabs(d.mass + d.mass_lost - m0) / m0, 1e-12);
  // Every y column alike (the initial state and the forces do not depend on y).
  const auto fill = s.gather_fill_levels();
  if (world_rank() == 0)
    for (int z = 0; z < p.domain[2]; ++z)
      for (int y = 1; y < p.domain[1]; ++y)
        for (int x = 0; x < p.domain[0]; ++x) {
          const std::size_t a = (std::size_t(z) * p.domain[1] + y) * p.domain[0] + x;
          const std::size_t b = std::size_t(z) * p.domain[1] * p.domain[0] + x;
          ASSERT_NEAR(fill[a], fill[b], 1e-9) << x + 1 << "," << y + 1 << "," << z + 1;
        }
}

// The surge front of a collapsing column against Martin & Moyce (1952), column width a, height 2a
// (n^2 = 2), a 2D dam (y periodic): front Z = x / a at T = t sqrt(2 g / a). Their measured Z(T) is
// about 2.33 at T = 2 and 3.67 at T = 3. With a = 24 cells the front lags it by 7-10 % (a no-slip floor
// at this resolution; it converges towards it with a and 1/viscosity); the bound is 15 % below, 5 % above.
TEST(FreeSurface, DamFrontFollowsMartinMoyce) {
  const int a = 24;
  FreeSurfaceParams p;
  p.domain = {10 * a, 2, 3 * a};
  p.periodic = {false, true, false};
  p.tau = 0.55;
  p.gravity = {0, 0, -2e-4};
  p.liquid = {{{1, 1, 1}, {a, 2, 2 * a}}};
  Comm comm(MPI_COMM_WORLD, p.domain, p.periodic);
  FreeSurfaceSolver s(p, comm);
  const double time_scale = std::sqrt(2 * 2e-4 / a);
  const std::array<std::pair<double, double>, 2> martin_moyce{{{2.0, 2.33}, {3.0, 3.67}}};
  std::int64_t t = 0;
  for (const auto& [T, Z_mm] : martin_moyce) {
    while (double(t) * time_scale < T) s.step(), ++t;
    const auto fill = s.gather_fill_levels();
    if (world_rank() != 0) continue;
    int front = 0;
    for (int x = 0; x < p.domain[0]; ++x)
      if (fill[std::size_t(x)] > 0.5) front = x + 1;  // the floor row (z = 1, y = 1)
    const double Z = double(front) / a;
    note("dam front at T = %.2f: Z = %.3f (Martin & Moyce %.2f)", T, Z, Z_mm);
    EXPECT_GT(Z, 0.85 * Z_mm) << "T = " << T;
    EXPECT_LT(Z, 1.05 * Z_mm) << "T = " << T;
  }
}

TEST(FreeSurface, RejectsBadParameters) {
  FreeSurfaceParams p = small_dam();
  p.liquid = {{{1, 1, 1}, {40, 8, 16}}};
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p = small_dam();
  p.liquid.clear();
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p = small_dam();
  p.tau = 0.5;
  EXPECT_THROW(p.validate(), std::invalid_argument);
}
