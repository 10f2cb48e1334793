/* The C side of the layout check (layout.f90): sizes and member offsets of the structs module povstream
 * binds, as this C compiler lays them out from the installed adaptor.h. */
#include <povstream/adaptor.h>
#include <stddef.h>
#include <stdint.h>

#define PUT(x) out[n++] = (int64_t)(x)

/* Writes the numbers in the order layout.f90 lists them; returns how many. */
int povstream_layout_c(int64_t* out) {
  int n = 0;
  PUT(sizeof(povstream_patch));
  PUT(offsetof(povstream_patch, lo));
  PUT(offsetof(povstream_patch, hi));
  PUT(offsetof(povstream_patch, ghost));
  PUT(offsetof(povstream_patch, data));
  PUT(offsetof(povstream_patch, type));
  PUT(offsetof(povstream_patch, components));
  PUT(offsetof(povstream_patch, stride_x));
  PUT(offsetof(povstream_patch, stride_y));
  PUT(offsetof(povstream_patch, stride_z));
  PUT(offsetof(povstream_patch, stride_c));
  PUT(offsetof(povstream_frame_stats, frame));
  PUT(offsetof(povstream_frame_stats, dropped));
  PUT(offsetof(povstream_frame_stats, frames_produced));
  PUT(offsetof(povstream_frame_stats, frames_sent));
  PUT(offsetof(povstream_frame_stats, frames_dropped));
  PUT(offsetof(povstream_frame_stats, bytes_sent));
  PUT(offsetof(povstream_frame_stats, bytes_in_flight));
  PUT(offsetof(povstream_frame_stats, seconds));
  PUT(offsetof(povstream_frame_stats, frames_delivered));
  /* The members appended later, where the header has them (-1: not compared), then the struct's size
   * (compared only with every member there). */
#ifdef POVSTREAM_HAS_OBJECTS_REJECTED
  PUT(offsetof(povstream_frame_stats, objects_rejected));
#else
  PUT(-1);
#endif
#ifdef POVSTREAM_HAS_SERVER_ALIVE
  PUT(offsetof(povstream_frame_stats, server_alive));
  PUT(offsetof(povstream_frame_stats, reconnects));
#else
  PUT(-1);
  PUT(-1);
#endif
#ifdef POVSTREAM_HAS_REDIRECTS
  PUT(offsetof(povstream_frame_stats, redirects));
  PUT(sizeof(povstream_frame_stats));
#else
  PUT(-1);
  PUT(-1); /* the Fortran type's size is not compared with a struct that is shorter */
#endif
#ifdef POVSTREAM_HAS_OBJECT
  PUT(sizeof(povstream_object));
  PUT(offsetof(povstream_object, id));
  PUT(offsetof(povstream_object, shape));
  PUT(offsetof(povstream_object, vis_type));
  PUT(offsetof(povstream_object, size));
  PUT(offsetof(povstream_object, position));
  PUT(offsetof(povstream_object, rotation));
  PUT(offsetof(povstream_object, velocity));
  PUT(offsetof(povstream_object, angular_velocity));
  PUT(offsetof(povstream_object, force));
#endif
  return n;
}

/* 1 if the ids C reads from two Fortran objects are the uint64 ids whose bit patterns layout.f90 set:
 * id = -1 is 2^64 - 1, ibset(5, 63) is 2^63 + 5 (Fortran has no unsigned integer; the bits are the id). */
int povstream_layout_ids(const void* last, const void* high) {
#ifdef POVSTREAM_HAS_OBJECT
  return ((const povstream_object*)last)->id == UINT64_MAX &&
         ((const povstream_object*)high)->id == ((UINT64_C(1) << 63) | 5);
#else
  (void)last;
  (void)high;
  return 1;
#endif
}
