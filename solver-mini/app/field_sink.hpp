#pragma once
// lbm-mini's side of the visualization: what the time loop needs from a field consumer.
// The one real implementation (povstream_sink.cpp) forwards to the povstream adaptor's C API.
#include <mpi.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "povstream/lbm/comm.hpp"

namespace lbm_mini {

// One local block of a double field in the solver's allocation (see povstream_patch).
struct FieldPatch {
  int lo[3] = {1, 1, 1}, hi[3] = {0, 0, 0};  // global interior box, 1-based, inclusive
  int ghost = 1;
  const double* data = nullptr;  // first element of the allocation (cell lo - ghost)
  int components = 1;
  std::int64_t stride_x = 1, stride_y = 0, stride_z = 0, stride_c = 0;
};

// A field of `components` interleaved doubles per cell in the allocation layout of `blk` (lbm-mini's
// density, velocity and fill levels all are).
inline FieldPatch block_field_patch(const povstream::lbm::BlockGeometry& blk, const double* data,
                                    int components) {
  FieldPatch fp;
  for (int a = 0; a < 3; ++a) {
    fp.lo[a] = blk.lo[a];
    fp.hi[a] = blk.hi[a];
  }
  fp.ghost = blk.ghost;
  fp.data = data;
  fp.components = components;
  fp.stride_x = components * blk.stride[0];
  fp.stride_y = components * blk.stride[1];
  fp.stride_z = components * blk.stride[2];
  fp.stride_c = 1;
  return fp;
}

// One local block of the solver's flag field (16-bit bit flags, one component).
struct FlagPatch {
  int lo[3] = {1, 1, 1}, hi[3] = {0, 0, 0};
  int ghost = 1;
  const std::uint16_t* data = nullptr;
  std::int64_t stride_x = 1, stride_y = 0, stride_z = 0;
};

// One rigid object's state for the frame (povstream_object): solver frame, lattice units.
struct ObjectRecord {
  std::uint64_t id = 0;
  int shape = 1;  // povstream_shape: 1 = sphere (size[0] = radius)
  int vis_type = 0;
  double size[3] = {0, 0, 0};
  double position[3] = {0, 0, 0};
  double rotation[4] = {1, 0, 0, 0};  // unit quaternion w, x, y, z: body -> solver frame
  double velocity[3] = {0, 0, 0};
  double angular_velocity[3] = {0, 0, 0};
  double force[3] = {0, 0, 0};
};

struct SinkStats {
  std::uint64_t frames_produced = 0, frames_sent = 0, frames_dropped = 0, bytes_sent = 0;
  // Acknowledged by the server (lags frames_sent while running).
  std::uint64_t frames_delivered = 0;
  double seconds = 0;                  // wall time spent in the consumer's calls
  std::uint64_t objects_put = 0;       // object states handed over on this rank
  std::uint64_t objects_rejected = 0;  // of those, refused by the adaptor (not finite, ...) on this rank
};

class FieldSink {
 public:
  virtual ~FieldSink() = default;
  virtual bool needs_field(const char* field) const = 0;
  // true: this step is written, put the fields. Throws std::runtime_error on an adaptor error.
  virtual bool begin_frame(std::int64_t step) = 0;
  virtual void put_field(const char* field, const FieldPatch& patch) = 0;
  virtual void put_flags(const char* field, const FlagPatch& patch) = 0;
  // The states of objects this rank owns. Objects the adaptor rejects (not finite, ...) are left out of
  // the frame, counted in stats().objects_rejected (after end_frame) and described in `rejected`; then
  // it returns true. The frame goes on either way.
  virtual bool put_objects(const ObjectRecord* objects, std::size_t count, std::string& rejected) = 0;
  // The fill levels of this rank's block (one component, 0 gas .. 1 liquid) for the scene's
  // `freesurface { }` block, for the current frame.
  virtual void put_fill_levels(const FieldPatch& fill) = 0;
  virtual void end_frame() = 0;
  virtual SinkStats stats() const = 0;
  virtual void close() = 0;  // idempotent; never hangs
};

// Opens the povstream adaptor on `comm` (collective). nullptr and `error` set on failure.
std::unique_ptr<FieldSink> open_povstream_sink(const std::string& parameter_file, MPI_Comm comm,
                                               const int domain[3], std::string& error);

}  // namespace lbm_mini
