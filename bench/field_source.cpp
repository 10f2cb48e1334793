// The solver of the report's DensField measures (bench/report/measures/densfield.py, isosurface.py): streams
// a float64 volume through the real adaptor to a `povstream serve`, as a solver's ranks would.
//
//   mpiexec -n R bench_field_source FILE.prm RAW NX NY NZ FRAMES [--go FILE]
//
// RAW holds NX*NY*NZ float64 values, x fastest (lbm-mini's `--dump-fields` .rho, or an analytic field the
// report wrote at the cell centres). Rank r holds the slab of x cells r*NX/R+1 .. (r+1)*NX/R with one ghost
// layer of NaN around it: the adaptor must take every halo value from the neighbour's real cells. Each of
// the FRAMES frames (steps 0, 1, ...) puts the volume as FIELD_DENS. With --go, the ranks send frame 0,
// then wait until FILE exists before the others, and after the last frame until FILE.end exists before they
// close: the report samples the server's CPU time at both waits, so the server's start, its static scene
// and the run's end are not counted in its time per frame.
//
// Prints on rank 0 "bytes_per_frame B" (the bulk bytes every rank handed to the network for one frame,
// summed over ranks) and "frames produced P sent S delivered D dropped X" (summed). Exit 1 when a frame
// was dropped or the server did not confirm every frame: a measurement over such a run would be wrong.
#include <sys/stat.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <limits>
#include <povstream/adaptor.hpp>
#include <string>
#include <thread>
#include <vector>

namespace {

bool exists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  std::string go;
  if (argc == 9 && std::string(argv[7]) == "--go") go = argv[8];
  if (argc != 7 && go.empty()) {
    if (rank == 0)
      std::fprintf(stderr,
                   "usage: mpiexec -n R bench_field_source FILE.prm RAW NX NY NZ FRAMES [--go FILE]\n");
    MPI_Finalize();
    return 2;
  }
  const int N[3] = {std::atoi(argv[3]), std::atoi(argv[4]), std::atoi(argv[5])};
  const int frames = std::atoi(argv[6]);
  if (N[0] < size || N[1] < 1 || N[2] < 1 || frames < 1) {
    if (rank == 0) std::fprintf(stderr, "bench_field_source: need NX >= ranks, NY, NZ >= 1, FRAMES >= 1\n");
    MPI_Finalize();
    return 2;
  }
  const std::size_t cells = std::size_t(N[0]) * N[1] * N[2];
  std::vector<double> all(cells);
  {
    std::ifstream in(argv[2], std::ios::binary);
    in.read(reinterpret_cast<char*>(all.data()), std::streamsize(cells * sizeof(double)));
    if (!in || in.peek() != std::char_traits<char>::eof()) {
      std::fprintf(stderr, "bench_field_source rank %d: %s: not %zu float64 values (%d x %d x %d)\n", rank,
                   argv[2], cells, N[0], N[1], N[2]);
      MPI_Finalize();
      return 2;
    }
  }
  constexpr int g = 1;
  const int lo[3] = {1 + rank * N[0] / size, 1, 1};
  const int hi[3] = {(rank + 1) * N[0] / size, N[1], N[2]};
  const int nx = hi[0] - lo[0] + 1 + 2 * g, ny = N[1] + 2 * g, nz = N[2] + 2 * g;
  std::vector<double> f(std::size_t(nx) * ny * nz, std::numeric_limits<double>::quiet_NaN());
  for (int k = 1; k <= N[2]; ++k)
    for (int j = 1; j <= N[1]; ++j)
      for (int i = lo[0]; i <= hi[0]; ++i)
        f[(std::size_t(k - 1 + g) * ny + (j - 1 + g)) * nx + (i - lo[0] + g)] =
            all[(std::size_t(k - 1) * N[1] + (j - 1)) * N[0] + (i - 1)];
  all = {};

  int rc = 0;
  try {
    povstream::AdaptorOptions options;
    options.parameter_file = argv[1];
    options.domain = {N[0], N[1], N[2]};
    auto vis = povstream::Adaptor::open(options, povstream::adaptor::make_mpi_comm(MPI_COMM_WORLD));
    povstream_patch patch;
    povstream_patch_contiguous(&patch, lo, hi, g, f.data(), POVSTREAM_FLOAT64, 1, 1);
    unsigned long long per_frame = 0, before = 0;
    for (int step = 0; step < frames; ++step) {
      if (step == 1 && !go.empty()) {
        if (rank == 0)
          while (!exists(go)) std::this_thread::sleep_for(std::chrono::milliseconds(2));
        MPI_Barrier(MPI_COMM_WORLD);
      }
      if (!vis->begin_frame(step)) continue;
      vis->put_field("FIELD_DENS", patch);
      povstream::FrameStats st;
      vis->end_frame(&st);
      if (step == 0) per_frame = st.bytes_sent - before;
      before = st.bytes_sent;
    }
    if (!go.empty()) {
      if (rank == 0)
        while (!exists(go + ".end")) std::this_thread::sleep_for(std::chrono::milliseconds(2));
      MPI_Barrier(MPI_COMM_WORLD);
    }
    vis->close();
    const auto st = vis->stats();
    unsigned long long mine[5] = {per_frame, st.frames_produced, st.frames_sent, st.frames_delivered,
                                  st.frames_dropped},
                       sum[5] = {};
    MPI_Reduce(mine, sum, 5, MPI_UNSIGNED_LONG_LONG, MPI_SUM, 0, MPI_COMM_WORLD);
    if (rank == 0) {
      std::printf("bytes_per_frame %llu\nframes produced %llu sent %llu delivered %llu dropped %llu\n",
                  sum[0], sum[1], sum[2], sum[3], sum[4]);
      const unsigned long long want = static_cast<unsigned long long>(frames) * size;
      if (sum[1] != want || sum[2] != want || sum[3] != want || sum[4] != 0) {
        std::fprintf(
            stderr,
            "bench_field_source: %llu of %llu frames (all ranks) delivered, %llu dropped: the run is "
            "not complete\n",
            sum[3], want, sum[4]);
        rc = 1;
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_field_source rank %d: %s\n", rank, e.what());
    rc = 1;
  }
  MPI_Bcast(&rc, 1, MPI_INT, 0, MPI_COMM_WORLD);
  MPI_Finalize();
  return rc;
}
