/* A toy solver attached with the C API exactly as README.md shows: each rank owns a slab in z of a
 * 16 x 16 x 8N domain, "computes" a density field and hands it to povstream every step; `spacing` in the
 * parameter file decides which steps are written. Exit 0 only if every written frame was sent. */
#include <povstream/adaptor.h>
#include <stdio.h>
#include <stdlib.h>

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (argc != 3) {
    fprintf(stderr, "usage: attach_c FILE.prm STEPS\n");
    return 2;
  }
  const long steps = atol(argv[2]);
  const int nx = 16, ny = 16, nz = 8;
  const int domain[3] = {nx, ny, nz * size};
  const int lo[3] = {1, 1, nz * rank + 1}, hi[3] = {nx, ny, nz * (rank + 1)};
  double* rho = calloc((size_t)(nx + 2) * (ny + 2) * (nz + 2), sizeof *rho); /* one ghost layer */

  char err[512];
  povstream_adaptor* vis = povstream_open(argv[1], MPI_COMM_WORLD, domain, NULL, err, sizeof err);
  if (!vis) {
    fprintf(stderr, "attach_c: %s\n", err);
    return 1;
  }
  povstream_frame_stats st = {0};
  for (long step = 0; step < steps; ++step) {
    for (int i = 0; i < (nx + 2) * (ny + 2) * (nz + 2); ++i) rho[i] = 1.0 + 0.001 * (double)((i + step) % 7);
    if (povstream_begin_frame(vis, step) == 1) {
      povstream_patch p;
      povstream_patch_contiguous(&p, lo, hi, 1, rho, POVSTREAM_FLOAT64, 1, 1);
      if (povstream_put_field(vis, "FIELD_DENS", &p) != POVSTREAM_OK ||
          povstream_end_frame(vis, &st) == POVSTREAM_ERROR) {
        fprintf(stderr, "attach_c: %s\n", povstream_last_error(vis));
        return 1;
      }
    }
  }
  povstream_close(vis);
  free(rho);
  const int ok = st.frames_produced > 0 && st.frames_sent == st.frames_produced;
  if (!ok)
    fprintf(stderr, "attach_c rank %d: %llu frames produced, %llu sent, %llu dropped\n", rank,
            (unsigned long long)st.frames_produced, (unsigned long long)st.frames_sent,
            (unsigned long long)st.frames_dropped);
  int all = 0;
  MPI_Allreduce(&ok, &all, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
  MPI_Finalize();
  return all ? 0 : 1;
}
