// A small MPI solver attached through the public adaptor API that writes the linear field
//   f(x, y, z) = 2 + 0.3 x - 0.2 y + 0.45 z   (x, y, z: the cell centre, cell i centred at i - 0.5)
// as FIELD_DENS, one frame. Ranks hold blocks of a 12 x 10 x 8 domain: 2 in x, size/2 in y. Ghost layers
// hold NaN: what POV-Ray interpolates across rank borders must come from the neighbours' real cells.
//   linear_solver FILE.prm
// The adaptor's header first: it keeps MPI's C++ bindings out.
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <povstream/adaptor.hpp>
#include <vector>

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  int rc = 0;
  if (argc != 2 || size % 2 != 0) {
    if (rank == 0) std::fprintf(stderr, "usage: mpiexec -n 2K linear_solver FILE.prm\n");
    MPI_Finalize();
    return 2;
  }
  constexpr int N[3] = {12, 10, 8}, g = 1;
  const int px = 2, py = size / 2, rx = rank % px, ry = rank / px;
  const int lo[3] = {1 + rx * N[0] / px, 1 + ry * N[1] / py, 1};
  const int hi[3] = {(rx + 1) * N[0] / px, (ry + 1) * N[1] / py, N[2]};
  const int nx = hi[0] - lo[0] + 1 + 2 * g, ny = hi[1] - lo[1] + 1 + 2 * g, nz = hi[2] - lo[2] + 1 + 2 * g;
  std::vector<double> f(std::size_t(nx) * ny * nz, std::numeric_limits<double>::quiet_NaN());
  for (int k = lo[2]; k <= hi[2]; ++k)
    for (int j = lo[1]; j <= hi[1]; ++j)
      for (int i = lo[0]; i <= hi[0]; ++i)
        f[(std::size_t(k - lo[2] + g) * ny + (j - lo[1] + g)) * nx + (i - lo[0] + g)] =
            2 + 0.3 * (i - 0.5) - 0.2 * (j - 0.5) + 0.45 * (k - 0.5);
  try {
    povstream::AdaptorOptions options;
    options.parameter_file = argv[1];
    options.domain = {N[0], N[1], N[2]};
    auto vis = povstream::Adaptor::open(options, povstream::adaptor::make_mpi_comm(MPI_COMM_WORLD));
    povstream_patch patch;
    povstream_patch_contiguous(&patch, lo, hi, g, f.data(), POVSTREAM_FLOAT64, 1, 1);
    if (vis->begin_frame(0)) {
      vis->put_field("FIELD_DENS", patch);
      vis->end_frame();
    }
    vis->close();
    const auto st = vis->stats();
    if (st.frames_delivered != 1) {
      std::fprintf(stderr, "linear_solver rank %d: %llu frames delivered\n", rank,
                   static_cast<unsigned long long>(st.frames_delivered));
      rc = 1;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "linear_solver rank %d: %s\n", rank, e.what());
    rc = 1;
  }
  MPI_Finalize();
  return rc;
}
