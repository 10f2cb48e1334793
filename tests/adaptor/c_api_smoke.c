/* The C API from C, under MPI: open with no server listening, stream frames (a field, a flag field and
 * objects), count drops and rejected objects, close.
 * Exit 0 only if every rank's counts add up, close returned, and nothing is said to be delivered. */
#include <math.h>
#include <povstream/adaptor.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (argc < 3) {
    fprintf(stderr, "usage: c_api_smoke FILE.prm ENDPOINT\n");
    return 2;
  }
  const int domain[3] = {16, 16, 8 * size};
  char err[512];
  povstream_adaptor* a = povstream_open(argv[1], MPI_COMM_WORLD, domain, argv[2], err, sizeof err);
  if (!a) {
    fprintf(stderr, "open failed: %s\n", err);
    return 1;
  }
  /* This rank's block: a slab in z. */
  const int lo[3] = {1, 1, 8 * rank + 1}, hi[3] = {16, 16, 8 * rank + 8};
  float* rho = malloc(sizeof(float) * 18 * 18 * 10);
  for (int i = 0; i < 18 * 18 * 10; ++i) rho[i] = 1.0f;
  povstream_patch p;
  povstream_patch_contiguous(&p, lo, hi, 1, rho, POVSTREAM_FLOAT32, 1, 1);
  /* Its flag field: u8, one ghost layer, an obstacle bit (256 does not fit in u8: flag 2 here), which the
   * solver names, as waLBerla hands out bits at run time: the CellField's OBSTACLE is then 2, not 256. */
  if (povstream_name_flag(a, "FLAG_FIELD", "Obstacle", 2) != POVSTREAM_OK ||
      povstream_name_flag(a, "FLAG_FIELD", "Fluid", 1) != POVSTREAM_OK) {
    fprintf(stderr, "name_flag failed: %s\n", povstream_last_error(a));
    return 1;
  }
  if (povstream_name_flag(a, "FLAG_FIELD", NULL, 4) != POVSTREAM_ERROR ||
      povstream_name_flag(a, "FLAG_FIELD", "Wall", 0) != POVSTREAM_ERROR ||
      povstream_name_flag(NULL, "FLAG_FIELD", "Wall", 4) != POVSTREAM_ERROR) {
    fprintf(stderr, "name_flag took a NULL name, bits 0 or no adaptor\n");
    return 1;
  }
  unsigned char* flags = malloc(18 * 18 * 10);
  for (int i = 0; i < 18 * 18 * 10; ++i) flags[i] = (unsigned char)(i % 7 == 0 ? 2 : 1);
  povstream_patch fp;
  povstream_patch_contiguous(&fp, lo, hi, 1, flags, POVSTREAM_UINT8, 1, 1);
  povstream_frame_stats st = {0};
  int frames = 0;
  for (long step = 0; step < 400; ++step) {
    int w = povstream_begin_frame(a, step);
    if (w < 0) return 1;
    if (!w) continue;
    /* Every put: OK, or DROPPED once the tiny queue is full. */
    if (povstream_put_field(a, "FIELD_DENS", &p) == POVSTREAM_ERROR) {
      fprintf(stderr, "put failed: %s\n", povstream_last_error(a));
      return 1;
    }
    if (povstream_put_flags(a, "FLAG_FIELD", &fp) == POVSTREAM_ERROR) {
      fprintf(stderr, "put_flags failed: %s\n", povstream_last_error(a));
      return 1;
    }
    /* Once the flag field was put, its flags' names are fixed. */
    if (step == 0 && (povstream_name_flag(a, "FLAG_FIELD", "Inflow", 4) != POVSTREAM_ERROR ||
                      !strstr(povstream_last_error(a), "FLAG_FIELD was already put"))) {
      fprintf(stderr, "name_flag after put_flags: %s\n", povstream_last_error(a));
      return 1;
    }
    /* A flag field of floats is refused with a reason, and the frame goes on. */
    if (step == 0 && (povstream_put_flags(a, "FLAG_FIELD", &p) != POVSTREAM_ERROR ||
                      !strstr(povstream_last_error(a), "a flag field has POVSTREAM_UINT8"))) {
      fprintf(stderr, "put_flags took floats: %s\n", povstream_last_error(a));
      return 1;
    }
    /* Objects: a valid one travels (or the frame is dropped), a NaN one is refused with its cause. */
    povstream_object obj[2];
    memset(obj, 0, sizeof obj);
    for (int k = 0; k < 2; ++k) {
      obj[k].id = (uint64_t)(10 * rank + k);
      obj[k].shape = POVSTREAM_SPHERE;
      obj[k].size[0] = 2.0;
      obj[k].position[0] = obj[k].position[1] = 8.0;
      obj[k].position[2] = 8.0 * rank + 4.0;
      obj[k].rotation[0] = 1.0;
    }
    int ro = povstream_put_objects(a, obj, 1);
    if (ro != POVSTREAM_OK && ro != POVSTREAM_DROPPED) {
      fprintf(stderr, "put_objects failed: %s\n", povstream_last_error(a));
      return 1;
    }
    if (step == 0) {
      obj[1].position[2] = NAN;
      if (povstream_put_objects(a, obj, 2) != POVSTREAM_ERROR ||
          !strstr(povstream_last_error(a), "object 1 (id ") ||
          !strstr(povstream_last_error(a), "position[2] is nan")) {
        fprintf(stderr, "put_objects took a NaN position: %s\n", povstream_last_error(a));
        return 1;
      }
    }
    /* Fill levels (all liquid here): OK, or DROPPED once the tiny queue is full; normals of one
     * component are refused with a reason. */
    const int fill = povstream_put_fill_levels(a, &p, NULL);
    if (fill == POVSTREAM_ERROR) {
      fprintf(stderr, "put_fill_levels failed: %s\n", povstream_last_error(a));
      return 1;
    }
    if (step == 0 && (povstream_put_fill_levels(a, &p, &p) != POVSTREAM_ERROR ||
                      !strstr(povstream_last_error(a), "normals have 3 components, got 1"))) {
      fprintf(stderr, "put_fill_levels took scalar normals: %s\n", povstream_last_error(a));
      return 1;
    }
    if (povstream_end_frame(a, &st) == POVSTREAM_ERROR) return 1;
    if (fill == POVSTREAM_DROPPED && !st.dropped) {
      fprintf(stderr, "put_fill_levels said DROPPED in a frame that was not dropped\n");
      return 1;
    }
    ++frames;
  }
  povstream_frame_stats last = {0};
  povstream_close_stats(a, &last);
  free(rho);
  free(flags);
  int ok = frames == 200 && st.frames_produced == 200 && st.frames_sent + st.frames_dropped == 200 &&
           last.frames_produced == 200 && last.frames_delivered == 0 && st.objects_rejected == 1 &&
           last.objects_rejected == 1;
  if (!ok)
    fprintf(stderr, "rank %d: frames %d produced %llu sent %llu dropped %llu, after close delivered %llu\n",
            rank, frames, (unsigned long long)st.frames_produced, (unsigned long long)st.frames_sent,
            (unsigned long long)st.frames_dropped, (unsigned long long)last.frames_delivered);
  int all = 0;
  MPI_Allreduce(&ok, &all, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
  MPI_Finalize();
  return all ? 0 : 1;
}
