#pragma once
// A thin wrapper over MPI for a Cartesian block decomposition with one ghost layer.
//
// The global domain of N = (Nx, Ny, Nz) interior cells is split into dims[0] x dims[1] x dims[2] blocks
// (MPI_Dims_create, never more blocks than cells along an axis); each rank owns one block. Cells are
// numbered 1..N globally (the ghost layer of the whole domain is cell 0 and N+1), x fastest.
#include <mpi.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace povstream::lbm {

// One rank's block: its interior box in global cells and the layout of its allocation
// (interior plus one ghost layer, x fastest).
struct BlockGeometry {
  std::array<int, 3> global{0, 0, 0};  // interior cells of the whole domain
  std::array<int, 3> lo{1, 1, 1};      // first interior cell of this block, global, 1-based
  std::array<int, 3> hi{0, 0, 0};      // last interior cell, inclusive
  std::array<int, 3> n{0, 0, 0};       // interior cells of this block (hi - lo + 1)
  static constexpr int ghost = 1;
  std::array<std::ptrdiff_t, 3> stride{1, 0, 0};  // elements between neighbours in x, y, z
  std::ptrdiff_t cells = 0;                       // allocated cells: (nx+2)(ny+2)(nz+2)

  // Local coordinates 0..n+1 (0 and n+1 are ghosts) to the index into the allocation.
  std::ptrdiff_t index(int i, int j, int k) const { return i + stride[1] * j + stride[2] * k; }
  // Local coordinate to global 1-based coordinate along an axis.
  int to_global(int axis, int local) const { return lo[axis] - 1 + local; }
  std::int64_t interior_cells() const { return std::int64_t(n[0]) * n[1] * n[2]; }
};

// Splits `cells` along an axis into `parts`: the first (cells % parts) parts get one cell more.
// Returns {first cell (1-based), count} of part `index`.
std::array<int, 2> split_axis(int cells, int parts, int index);

class Comm {
 public:
  // Collective over `parent`. dims entries > 0 are fixed, 0 lets MPI_Dims_create choose.
  // Throws std::runtime_error if the ranks cannot be laid out on the domain.
  Comm(MPI_Comm parent, const std::array<int, 3>& global_cells, const std::array<bool, 3>& periodic,
       std::array<int, 3> dims = {0, 0, 0});
  ~Comm();
  Comm(const Comm&) = delete;
  Comm& operator=(const Comm&) = delete;

  MPI_Comm comm() const { return cart_; }
  int rank() const { return rank_; }
  int size() const { return size_; }
  const std::array<int, 3>& dims() const { return dims_; }
  const std::array<int, 3>& coords() const { return coords_; }
  const std::array<bool, 3>& periodic() const { return periodic_; }
  const BlockGeometry& block() const { return block_; }
  // Rank of the neighbour along `axis` on side dir = -1 or +1 (MPI_PROC_NULL at a non-periodic face).
  int neighbor(int axis, int dir) const { return neighbors_[axis][dir > 0 ? 1 : 0]; }

  // Halo exchange of a D3Q19 population field in SoA layout (19 arrays of block().cells doubles, one
  // after the other). Only the populations that stream across a face are sent (5 of 19 per face);
  // axes are exchanged one after the other (x, then y including the x ghosts, then z including x and
  // y ghosts), which also fills the edge ghosts that the diagonal directions read.
  void exchange_populations(double* f);

  double sum(double v) const;
  double max(double v) const;
  std::int64_t min(std::int64_t v) const;
  void sum_in_place(double* v, int count) const;

  // Gathers an interior field (allocation layout of block(), `components` interleaved per cell) to
  // rank 0 as the whole domain, x fastest, components interleaved. Other ranks get an empty vector.
  std::vector<double> gather(const double* field, int components) const;

 private:
  MPI_Comm cart_ = MPI_COMM_NULL;
  int rank_ = 0, size_ = 1;
  std::array<int, 3> dims_{1, 1, 1}, coords_{0, 0, 0};
  std::array<bool, 3> periodic_{false, false, false};
  std::array<std::array<int, 2>, 3> neighbors_{};
  BlockGeometry block_;
  std::vector<double> send_, recv_;
};

}  // namespace povstream::lbm
