/* povstream adaptor: the C API a solver links against (C, C++, Fortran via iso_c_binding).
 *
 *   povstream_adaptor* a = povstream_open("run.prm", MPI_COMM_WORLD, domain, NULL, err, sizeof err);
 *   for (step = 0; step < n; ++step) {
 *     solve(step);
 *     if (povstream_begin_frame(a, step) == 1) {          // this step is written (per `spacing`)
 *       povstream_put_field(a, "FIELD_VELOCITY", &patch); // every local block, every field
 *       povstream_end_frame(a, &stats);
 *     }
 *   }
 *   povstream_close(a);
 *
 * No call blocks the solver for long: with no server, or a slow one, frames are dropped (policy `drop`)
 * or waited for up to `block_timeout` (policy `block`), and counted. No call aborts the process.
 */
#ifndef POVSTREAM_ADAPTOR_H
#define POVSTREAM_ADAPTOR_H

/* Only MPI's C API is used: keep the deprecated C++ bindings (and their link dependency) out. */
#ifndef OMPI_SKIP_MPICXX
#define OMPI_SKIP_MPICXX 1
#endif
#ifndef MPICH_SKIP_MPICXX
#define MPICH_SKIP_MPICXX 1
#endif
#include <mpi.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct povstream_adaptor povstream_adaptor;

/* What every put_* (put_field, put_flags, put_objects, put_fill_levels) and end_frame return, alike:
 *   POVSTREAM_OK       the data was taken (copied) for the frame;
 *   POVSTREAM_DROPPED  the frame is dropped: the queue was full (policy `drop`, or `block` after
 *                      `block_timeout`), so this call's data was not taken, nor will any later put's of the
 *                      same frame be; counted, the solver goes on (the next frame starts afresh);
 *   POVSTREAM_ERROR    misuse (bad arguments, outside a frame, a flag value the flag field cannot hold, an
 *                      invalid object): see povstream_last_error; wins over DROPPED. */
typedef enum povstream_status {
  POVSTREAM_OK = 0,
  POVSTREAM_ERROR = -1,
  POVSTREAM_DROPPED = -2
} povstream_status;

/* Fields (put_field) are floating point; flag fields (put_flags) are unsigned integers. */
typedef enum povstream_value_type {
  POVSTREAM_FLOAT32 = 1,
  POVSTREAM_FLOAT64 = 2,
  POVSTREAM_UINT8 = 3,
  POVSTREAM_UINT16 = 4,
  POVSTREAM_UINT32 = 5
} povstream_value_type;

/* A local block of a field, as the solver stores it.
 * lo/hi: inclusive global cell interval of the block's interior, 1-based (the ghost layer is cell 0).
 * ghost: ghost layers around the interior in the allocation.
 * data:  address of the allocation's first element: cell (lo - ghost) in every dimension, component 0.
 * stride_x/y/z/c: distance in elements between neighbours in x, y, z and between components. */
typedef struct povstream_patch {
  int lo[3];
  int hi[3];
  int ghost;
  const void* data;
  povstream_value_type type;
  int components; /* 1 (scalar) or 3 (vector: a DensField ships its Euclidean norm, a VectorField all 3) */
  int64_t stride_x, stride_y, stride_z, stride_c;
} povstream_patch;

typedef struct povstream_frame_stats {
  uint64_t frame;           /* number of the frame just ended (from 0, in the order written) */
  int dropped;              /* 1 if this frame was dropped on this rank */
  uint64_t frames_produced; /* frames begun on this rank */
  uint64_t frames_sent;     /* frames not dropped, handed to the network (not necessarily arrived) */
  uint64_t frames_dropped;
  uint64_t bytes_sent;      /* bulk bytes handed to the network */
  uint64_t bytes_in_flight; /* bulk bytes not yet written to the network */
  double seconds;           /* wall time this rank has spent in begin_frame, put_field and end_frame */
  /* Frames the server has acknowledged reading (dropped ones not counted). The server answers every so
   * often while frames arrive, so this lags frames_sent during a run; final after close. */
  uint64_t frames_delivered;
  /* Objects put_objects refused on this rank (not finite, unknown shape, size not positive, quaternion not
   * unit), over the run. */
  uint64_t objects_rejected;
  /* 1 while the server answers; 0 once it is gone: the connection was lost, or no answer came for
   * `server_timeout` seconds after a frame (frames are then dropped once the queue is full, or waited for
   * up to `block_timeout` in policy `block`). 1 again when it answers. */
  int server_alive;
  /* Times this rank said Hello again: its connection was made again after it was lost (a server restarted,
   * replaced, or dropped for silence), or the server did not know the run. */
  uint64_t reconnects;
  /* Times this rank followed a server's redirect to the server process that takes it (a K-process server
   * job's process 0 sends each rank there once) and said Hello there. A return to the configured endpoint
   * after that server was lost counts in reconnects. */
  uint64_t redirects;
} povstream_frame_stats;

/* Rigid objects (Listing 3). Units: lattice cells, in the solver's frame (x, y, z; not POV-Ray's): the
 * cell with 1-based global index i spans [i - 1, i] along each axis, so its centre is at i - 0.5. */
typedef enum povstream_shape {
  POVSTREAM_SPHERE = 1,   /* size[0] = radius */
  POVSTREAM_BOX = 2,      /* size = full edge lengths along the body's x, y, z axes */
  POVSTREAM_CAPSULE = 3,  /* size[0] = radius, size[1] = length of the cylindrical part, along the body's x axis */
  POVSTREAM_CYLINDER = 4, /* size[0] = radius, size[1] = length, along the body's x axis */
  POVSTREAM_PLANE = 5     /* through `position`, normal = the body's +z axis; size unused */
} povstream_shape;

typedef struct povstream_object {
  uint64_t id;                 /* the user's id, any value 0 .. 2^64 - 1 (e.g. a UID with the owning
                                  rank in its top bits): object<id>_position in the scene, its decimal
                                  digits; it travels exactly */
  int shape;                   /* povstream_shape */
  int vis_type;                /* PovVisType id, 0 = none (a default texture) */
  double size[3];
  double position[3];          /* centre of mass */
  double rotation[4];          /* unit quaternion w, x, y, z: body -> solver frame */
  double velocity[3];
  double angular_velocity[3];
  double force[3];             /* net force on the object */
} povstream_object;

/* Fills `patch` for a contiguous array with x fastest (component fastest when interleaved != 0,
 * i.e. array-of-structures; else one component plane after the other). */
void povstream_patch_contiguous(povstream_patch* patch, const int lo[3], const int hi[3], int ghost,
                                const void* data, povstream_value_type type, int components, int interleaved);

/* Opens the adaptor on every rank of `comm` (collective).
 * endpoint: the server, e.g. "tcp://127.0.0.1:5555" or "tcp:127.0.0.1:5555"; NULL/"" ->
 *           $POVSTREAM_ENDPOINT -> `server` key.
 * domain:   interior cells in x, y, z. Returns NULL on error and writes the reason to err.
 * The cell size dx (values without `L` are divided by it) is the parameter file's `dx`, in the solver's
 * block beside `domain` (what `povstream check` uses), else 1: povstream_open_dx passes the solver's. */
povstream_adaptor* povstream_open(const char* parameter_file, MPI_Comm comm, const int domain[3],
                                  const char* endpoint, char* err, size_t err_len);
/* The same with a Fortran communicator handle. */
povstream_adaptor* povstream_open_f(const char* parameter_file, MPI_Fint comm, const int domain[3],
                                    const char* endpoint, char* err, size_t err_len);
/* povstream_open with the solver's cell size dx (> 0, physical units). If the parameter file gives a `dx`
 * too, the two must agree (to 1e-6 relative): else open fails, naming both values and the file. */
povstream_adaptor* povstream_open_dx(const char* parameter_file, MPI_Comm comm, const int domain[3],
                                     double dx, const char* endpoint, char* err, size_t err_len);
/* The same with a Fortran communicator handle. */
povstream_adaptor* povstream_open_dx_f(const char* parameter_file, MPI_Fint comm, const int domain[3],
                                       double dx, const char* endpoint, char* err, size_t err_len);

/* 1 if the scene needs this field (a solver may skip computing the others), else 0. */
int povstream_needs_field(const povstream_adaptor* a, const char* field);

/* 1: this step is written, put the fields; 0: not written, skip; POVSTREAM_ERROR. */
int povstream_begin_frame(povstream_adaptor* a, int64_t step);
/* Hands over one local block of a field (any number of blocks per rank). The data is copied (only
 * the cells inside DensField boxes) before the call returns. Returns a povstream_status. */
int povstream_put_field(povstream_adaptor* a, const char* field, const povstream_patch* patch);
/* Names a flag of the solver's flag field `flag_field`: the flag called `name` is `bits` (nonzero; usually
 * one bit, a mask of several bits allowed), as waLBerla's FlagField::registerFlag(FlagUID("NoSlip")) hands
 * bits out in registration order at run time. A CellField `flag { value NAME; }` of that flag field then
 * selects the cells whose flags contain those bits. Names compare case-insensitively with underscores
 * ignored (`NOSLIP` is "NoSlip"). Once the solver names any flag of a flag field, a CellField of that field
 * may only use the names the solver gave (another name is POVSTREAM_ERROR at put_flags, naming the flag's
 * place in the parameter file, the names given and the closest one); if it names none, the built-in names
 * apply (FLUID 1, NOSLIP 256, ...: docs/SCENE.md). An integer `value` is used as it is. Call it on every
 * rank alike, after open and before that flag field's first put_flags: after it, POVSTREAM_ERROR naming the
 * field. Naming a flag again with the same bits changes nothing, with other bits is POVSTREAM_ERROR.
 * Bits beyond the 32nd are taken, but a CellField that resolves to them cannot be drawn (flag fields are
 * u8, u16 or u32): POVSTREAM_ERROR at put_flags. Returns a povstream_status (OK or ERROR). */
int povstream_name_flag(povstream_adaptor* a, const char* flag_field, const char* name, uint64_t bits);
/* Hands over one local block of a flag field (u8, u16 or u32 flags, components 1, any strides: the same
 * patch description as fields). `field` names the flag field; a CellField without `field` shows
 * "FLAG_FIELD". Only each CellField flag's selection of the block's cells travels, and only when it
 * changed since the last time it was sent (every POVSTREAM_FULL_MASK_EVERY frames it is sent whole, so a
 * server that attaches later gets it). The flags are read before the call returns. The first put_flags of
 * a flag field resolves its CellFields' flag names (povstream_name_flag). A CellField flag value with bits
 * the patch's type cannot hold (256 in a u8 field) is POVSTREAM_ERROR, naming the CellField, the value and
 * the type: no cell could ever carry it. Returns a povstream_status. */
int povstream_put_flags(povstream_adaptor* a, const char* field, const povstream_patch* patch);
#define POVSTREAM_FULL_MASK_EVERY 32
/* Puts object states this rank owns for the current frame (any number of calls per frame). Each object
 * is validated: finite numbers, known shape, positive size, |q| within 1e-3 of 1 (normalized then);
 * an invalid one is not sent, counted (stats.objects_rejected) and named in povstream_last_error;
 * the valid ones travel. Returns a povstream_status: POVSTREAM_ERROR if any was rejected.
 * The solver calls it on the rank that owns each object (e.g. the rank whose block holds its centre): the
 * server keys objects by id, and of two ranks reporting the same id in one frame keeps the lower rank's. */
int povstream_put_objects(povstream_adaptor* a, const povstream_object* objects, size_t count);
/* Puts one local block of fill levels (0 gas .. 1 liquid; FLOAT32 or FLOAT64, one component) for the
 * `freesurface` block, and optionally the solver's interface normals (3 components, same block; NULL if
 * none). Only the band of cells the surface can pass through travels, plus a compact description of the
 * rest. Returns a povstream_status. */
int povstream_put_fill_levels(povstream_adaptor* a, const povstream_patch* fill,
                              const povstream_patch* normals);
/* Ends the frame: a povstream_status (DROPPED if the frame was dropped). stats may be NULL. */
int povstream_end_frame(povstream_adaptor* a, povstream_frame_stats* stats);
/* Flushes, says goodbye and waits for the server's answer (bounded by `close_timeout`), then frees. Gives
 * up after a second without progress, but waits for a server that had answered and dropped the connection
 * to come back (restarted, replaced: it then hears this rank's Hello and Bye again). Warns on stderr if the
 * server never answered or did not confirm every frame. Never hangs. a may be NULL. */
void povstream_close(povstream_adaptor* a);
/* The same, writing this rank's final counts to stats first (frames_delivered as the server confirmed
 * them). stats may be NULL. */
void povstream_close_stats(povstream_adaptor* a, povstream_frame_stats* stats);

const char* povstream_last_error(const povstream_adaptor* a);

#ifdef __cplusplus
}
#endif
#endif
