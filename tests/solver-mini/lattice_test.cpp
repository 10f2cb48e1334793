// D3Q19 lattice properties, equilibrium moments, the block split and the halo exchange.
#include "povstream/lbm/lattice.hpp"

#include <gtest/gtest.h>
#include <mpi.h>

#include <cmath>

#include "povstream/lbm/comm.hpp"
#include "povstream/lbm/solver.hpp"

using namespace povstream::lbm;
using L = D3Q19;

TEST(Lattice, WeightsAndIsotropy) {
  double w = 0, cc[3][3] = {};
  for (int q = 0; q < L::Q; ++q) {
    w += L::w[q];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) cc[a][b] += L::w[q] * L::c(q, a) * L::c(q, b);
  }
  EXPECT_NEAR(w, 1.0, 1e-15);
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) EXPECT_NEAR(cc[a][b], a == b ? L::cs2 : 0.0, 1e-15);
  // Fourth moment: sum w c_a c_a c_b c_b = cs^4 (1 + 2 delta_ab)
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      double m = 0;
      for (int q = 0; q < L::Q; ++q) m += L::w[q] * L::c(q, a) * L::c(q, a) * L::c(q, b) * L::c(q, b);
      EXPECT_NEAR(m, L::cs2 * L::cs2 * (a == b ? 3 : 1), 1e-15);
    }
}

TEST(Lattice, OppositesAndUniqueness) {
  for (int q = 0; q < L::Q; ++q) {
    const int o = L::opposite(q);
    EXPECT_EQ(L::opposite(o), q);
    for (int a = 0; a < 3; ++a) EXPECT_EQ(L::c(o, a), -L::c(q, a));
    EXPECT_EQ(L::w[o], L::w[q]);
    for (int p = 0; p < q; ++p)
      EXPECT_FALSE(L::cx[p] == L::cx[q] && L::cy[p] == L::cy[q] && L::cz[p] == L::cz[q]);
    const int n2 = L::cx[q] * L::cx[q] + L::cy[q] * L::cy[q] + L::cz[q] * L::cz[q];
    EXPECT_EQ(L::w[q], n2 == 0 ? L::w0 : (n2 == 1 ? L::w1 : L::w2));
  }
}

TEST(Lattice, EquilibriumMoments) {
  const double rho = 1.03, u[3] = {0.02, -0.015, 0.007};
  double m0 = 0, m1[3] = {}, m2[3][3] = {};
  for (int q = 0; q < L::Q; ++q) {
    const double f = Solver::equilibrium(q, rho, u[0], u[1], u[2]);
    m0 += f;
    for (int a = 0; a < 3; ++a) {
      m1[a] += L::c(q, a) * f;
      for (int b = 0; b < 3; ++b) m2[a][b] += L::c(q, a) * L::c(q, b) * f;
    }
  }
  EXPECT_NEAR(m0, rho, 1e-15);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(m1[a], rho * u[a], 1e-16);
    for (int b = 0; b < 3; ++b) EXPECT_NEAR(m2[a][b], rho * (u[a] * u[b] + (a == b ? L::cs2 : 0)), 1e-15);
  }
}

TEST(Comm, SplitAxisCoversTheDomain) {
  for (int cells : {1, 5, 16, 50})
    for (int parts = 1; parts <= std::min(cells, 7); ++parts) {
      int next = 1;
      for (int i = 0; i < parts; ++i) {
        auto [first, count] = split_axis(cells, parts, i);
        EXPECT_EQ(first, next);
        EXPECT_GE(count, cells / parts);
        EXPECT_LE(count, cells / parts + 1);
        next = first + count;
      }
      EXPECT_EQ(next, cells + 1);
    }
}

TEST(Comm, ThinAxesAreNotSplit) {
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  Comm comm(MPI_COMM_WORLD, {40, 1, 2}, {false, true, false});
  EXPECT_EQ(comm.dims()[0] * comm.dims()[1] * comm.dims()[2], size);
  EXPECT_EQ(comm.dims()[1], 1);
  EXPECT_LE(comm.dims()[2], 2);
  EXPECT_GE(comm.block().n[0], 1);
}

// Fills every population with a code of (global cell, q); after the exchange every ghost value that a
// fluid cell pulls must carry the code of the cell it mirrors (periodic axes wrapped).
TEST(Comm, HaloExchangeFillsFacesAndEdges) {
  const std::array<int, 3> N{7, 6, 5};
  for (int per = 0; per < 8; ++per) {
    const std::array<bool, 3> periodic{bool(per & 1), bool(per & 2), bool(per & 4)};
    Comm comm(MPI_COMM_WORLD, N, periodic);
    const BlockGeometry& b = comm.block();
    auto code = [&](int gx, int gy, int gz, int q) { return double(q) + 100.0 * (gx + 10 * (gy + 10 * gz)); };
    std::vector<double> f(std::size_t(b.cells) * L::Q, -1.0);
    for (int q = 0; q < L::Q; ++q)
      for (int k = 1; k <= b.n[2]; ++k)
        for (int j = 1; j <= b.n[1]; ++j)
          for (int i = 1; i <= b.n[0]; ++i)
            f[q * b.cells + b.index(i, j, k)] =
                code(b.to_global(0, i), b.to_global(1, j), b.to_global(2, k), q);
    comm.exchange_populations(f.data());
    int checked = 0, wrong = 0;
    for (int k = 1; k <= b.n[2]; ++k)
      for (int j = 1; j <= b.n[1]; ++j)
        for (int i = 1; i <= b.n[0]; ++i)
          for (int q = 1; q < L::Q; ++q) {
            const int li = i - L::cx[q], lj = j - L::cy[q], lk = k - L::cz[q];
            int g[3] = {b.to_global(0, li), b.to_global(1, lj), b.to_global(2, lk)};
            bool inside = true;
            for (int a = 0; a < 3; ++a) {
              if (g[a] >= 1 && g[a] <= N[a]) continue;
              if (!periodic[a]) inside = false;
              g[a] = g[a] < 1 ? g[a] + N[a] : g[a] - N[a];
            }
            if (!inside) continue;  // a domain boundary: the boundary handling writes it
            ++checked;
            if (f[q * b.cells + b.index(li, lj, lk)] != code(g[0], g[1], g[2], q)) ++wrong;
          }
    EXPECT_GT(checked, 0);
    EXPECT_EQ(wrong, 0) << "periodic " << periodic[0] << periodic[1] << periodic[2];
  }
}

TEST(Comm, GatherAssemblesTheDomain) {
  Comm comm(MPI_COMM_WORLD, {9, 5, 4}, {false, false, false});
  const BlockGeometry& b = comm.block();
  std::vector<double> field(std::size_t(b.cells) * 2, -7.0);
  for (int k = 1; k <= b.n[2]; ++k)
    for (int j = 1; j <= b.n[1]; ++j)
      for (int i = 1; i <= b.n[0]; ++i) {
        const auto x = b.index(i, j, k);
        const int gi = b.to_global(0, i) - 1, gj = b.to_global(1, j) - 1, gk = b.to_global(2, k) - 1;
        field[2 * x] = gi + 9 * (gj + 5 * gk);
        field[2 * x + 1] = -field[2 * x];
      }
  const auto all = comm.gather(field.data(), 2);
  if (comm.rank() == 0) {
    ASSERT_EQ(all.size(), 9u * 5 * 4 * 2);
    for (std::size_t g = 0; g < 9u * 5 * 4; ++g) {
      EXPECT_EQ(all[2 * g], double(g));
      EXPECT_EQ(all[2 * g + 1], -double(g));
    }
  } else {
    EXPECT_TRUE(all.empty());
  }
}
