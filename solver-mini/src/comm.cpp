#include "povstream/lbm/comm.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "povstream/lbm/lattice.hpp"

namespace povstream::lbm {

std::array<int, 2> split_axis(int cells, int parts, int index) {
  const int base = cells / parts, rem = cells % parts;
  const int count = base + (index < rem ? 1 : 0);
  const int first = 1 + index * base + (index < rem ? index : rem);
  return {first, count};
}

namespace {

std::array<int, 3> choose_dims(int size, const std::array<int, 3>& cells, std::array<int, 3> fixed) {
  for (int attempt = 0; attempt < 4; ++attempt) {
    std::array<int, 3> d = fixed;
    long long prod = 1;
    for (int a = 0; a < 3; ++a)
      if (d[a] > 0) prod *= d[a];
    if (prod <= 0 || size % prod != 0)
      throw std::runtime_error("cannot lay out " + std::to_string(size) +
                               " ranks: fixed dims do not divide it");
    if (MPI_Dims_create(size, 3, d.data()) != MPI_SUCCESS) throw std::runtime_error("MPI_Dims_create failed");
    bool ok = true;
    for (int a = 0; a < 3; ++a)
      if (d[a] > cells[a]) {
        ok = false;
        if (fixed[a] > 0)
          throw std::runtime_error("cannot split " + std::to_string(cells[a]) + " cells along axis " +
                                   std::to_string(a) + " into " + std::to_string(d[a]) + " blocks");
        fixed[a] = 1;  // too thin to split: keep it whole and let the other axes take the ranks
      }
    if (ok) return d;
  }
  throw std::runtime_error("cannot lay out " + std::to_string(size) + " ranks on a domain of " +
                           std::to_string(cells[0]) + "x" + std::to_string(cells[1]) + "x" +
                           std::to_string(cells[2]) + " cells");
}

}  // namespace

Comm::Comm(MPI_Comm parent, const std::array<int, 3>& global_cells, const std::array<bool, 3>& periodic,
           std::array<int, 3> dims)
    : periodic_(periodic) {
  for (int a = 0; a < 3; ++a)
    if (global_cells[a] < 1) throw std::runtime_error("domain needs at least one cell along every axis");
  int size = 1;
  MPI_Comm_size(parent, &size);
  dims_ = choose_dims(size, global_cells, dims);
  int periods[3] = {periodic[0], periodic[1], periodic[2]};
  // reorder = 0: rank r of the parent keeps its number, so the layout is reproducible.
  MPI_Cart_create(parent, 3, dims_.data(), periods, 0, &cart_);
  MPI_Comm_rank(cart_, &rank_);
  MPI_Comm_size(cart_, &size_);
  MPI_Cart_coords(cart_, rank_, 3, coords_.data());
  for (int a = 0; a < 3; ++a) MPI_Cart_shift(cart_, a, 1, &neighbors_[a][0], &neighbors_[a][1]);

  block_.global = global_cells;
  for (int a = 0; a < 3; ++a) {
    auto [first, count] = split_axis(global_cells[a], dims_[a], coords_[a]);
    block_.lo[a] = first;
    block_.n[a] = count;
    block_.hi[a] = first + count - 1;
  }
  block_.stride = {1, block_.n[0] + 2, std::ptrdiff_t(block_.n[0] + 2) * (block_.n[1] + 2)};
  block_.cells = block_.stride[2] * (block_.n[2] + 2);

  std::size_t largest = 0;
  for (int a = 0; a < 3; ++a) {
    std::size_t plane = std::size_t(block_.cells / (block_.n[a] + 2));
    largest = std::max(largest, plane);
  }
  send_.resize(5 * largest);
  recv_.resize(5 * largest);
}

Comm::~Comm() {
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (!finalized && cart_ != MPI_COMM_NULL) MPI_Comm_free(&cart_);
}

void Comm::exchange_populations(double* f) {
  using L = D3Q19;
  const BlockGeometry& b = block_;
  const std::ptrdiff_t N = b.cells;
  for (int a = 0; a < 3; ++a) {
    // Ranges of the plane: axes before `a` over the full allocation (their ghosts are already
    // filled), axes after `a` over the interior.
    std::array<int, 3> from{}, to{};
    for (int o = 0; o < 3; ++o) {
      from[o] = o < a ? 0 : 1;
      to[o] = o < a ? b.n[o] + 1 : b.n[o];
    }
    for (int dir : {+1, -1}) {
      int qs[5], nq = 0;
      for (int q = 1; q < L::Q; ++q)
        if (L::c(q, a) == dir) qs[nq++] = q;
      const int dest = neighbors_[a][dir > 0 ? 1 : 0];
      const int source = neighbors_[a][dir > 0 ? 0 : 1];
      const int send_plane = dir > 0 ? b.n[a] : 1;
      const int recv_plane = dir > 0 ? 0 : b.n[a] + 1;
      if (dest == MPI_PROC_NULL && source == MPI_PROC_NULL) continue;
      auto walk = [&](int plane, auto&& fn) {
        std::array<int, 3> lo = from, hi = to;
        lo[a] = hi[a] = plane;
        std::size_t m = 0;
        for (int qi = 0; qi < nq; ++qi) {
          double* fq = f + qs[qi] * N;
          for (int k = lo[2]; k <= hi[2]; ++k)
            for (int j = lo[1]; j <= hi[1]; ++j) {
              const std::ptrdiff_t row = b.index(0, j, k);
              for (int i = lo[0]; i <= hi[0]; ++i) fn(fq[row + i], m++);
            }
        }
        return m;
      };
      std::size_t count = 0;
      {
        std::array<int, 3> lo = from, hi = to;
        lo[a] = hi[a] = 0;
        count = std::size_t(nq);
        for (int o = 0; o < 3; ++o) count *= std::size_t(hi[o] - lo[o] + 1);
      }
      if (dest != MPI_PROC_NULL) walk(send_plane, [&](double& v, std::size_t m) { send_[m] = v; });
      MPI_Sendrecv(send_.data(), int(count), MPI_DOUBLE, dest, 100 + 2 * a + (dir > 0), recv_.data(),
                   int(count), MPI_DOUBLE, source, 100 + 2 * a + (dir > 0), cart_, MPI_STATUS_IGNORE);
      if (source != MPI_PROC_NULL) walk(recv_plane, [&](double& v, std::size_t m) { v = recv_[m]; });
    }
  }
}

double Comm::sum(double v) const {
  double r = 0;
  MPI_Allreduce(&v, &r, 1, MPI_DOUBLE, MPI_SUM, cart_);
  return r;
}

double Comm::max(double v) const {
  double r = 0;
  MPI_Allreduce(&v, &r, 1, MPI_DOUBLE, MPI_MAX, cart_);
  return r;
}

std::int64_t Comm::min(std::int64_t v) const {
  std::int64_t r = 0;
  MPI_Allreduce(&v, &r, 1, MPI_INT64_T, MPI_MIN, cart_);
  return r;
}

void Comm::sum_in_place(double* v, int count) const {
  MPI_Allreduce(MPI_IN_PLACE, v, count, MPI_DOUBLE, MPI_SUM, cart_);
}

std::vector<double> Comm::gather(const double* field, int components) const {
  const BlockGeometry& b = block_;
  std::vector<double> mine;
  mine.reserve(std::size_t(b.interior_cells()) * components);
  for (int k = 1; k <= b.n[2]; ++k)
    for (int j = 1; j <= b.n[1]; ++j)
      for (int i = 1; i <= b.n[0]; ++i) {
        const double* v = field + b.index(i, j, k) * components;
        for (int c = 0; c < components; ++c) mine.push_back(v[c]);
      }
  int box[6] = {b.lo[0], b.lo[1], b.lo[2], b.n[0], b.n[1], b.n[2]};
  std::vector<int> boxes(rank_ == 0 ? 6 * size_ : 0);
  MPI_Gather(box, 6, MPI_INT, boxes.data(), 6, MPI_INT, 0, cart_);
  std::vector<int> counts, displs;
  std::vector<double> all;
  if (rank_ == 0) {
    counts.resize(size_);
    displs.resize(size_);
    int off = 0;
    for (int r = 0; r < size_; ++r) {
      counts[r] = boxes[6 * r + 3] * boxes[6 * r + 4] * boxes[6 * r + 5] * components;
      displs[r] = off;
      off += counts[r];
    }
    all.resize(std::size_t(off));
  }
  MPI_Gatherv(mine.data(), int(mine.size()), MPI_DOUBLE, all.data(), counts.data(), displs.data(), MPI_DOUBLE,
              0, cart_);
  std::vector<double> global;
  if (rank_ == 0) {
    const std::size_t gx = b.global[0], gy = b.global[1], gz = b.global[2];
    global.assign(gx * gy * gz * components, 0.0);
    for (int r = 0; r < size_; ++r) {
      const int* bx = &boxes[6 * r];
      std::size_t m = std::size_t(displs[r]);
      for (int k = 0; k < bx[5]; ++k)
        for (int j = 0; j < bx[4]; ++j)
          for (int i = 0; i < bx[3]; ++i) {
            const std::size_t g = (std::size_t(bx[0] - 1 + i) +
                                   gx * (std::size_t(bx[1] - 1 + j) + gy * std::size_t(bx[2] - 1 + k)));
            for (int c = 0; c < components; ++c) global[g * components + c] = all[m++];
          }
    }
    (void)gz;
  }
  return global;
}

}  // namespace povstream::lbm
