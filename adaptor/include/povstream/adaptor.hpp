#pragma once
// povstream adaptor, C++ API. The C API (adaptor.h) is a thin wrapper over this.
//
//   auto a = povstream::Adaptor::open({"run.prm", {nx, ny, nz}}, povstream::adaptor::make_mpi_comm(comm));
//   if (a->begin_frame(step)) { a->put_field("FIELD_VELOCITY", patch); a->put_flags("FLAG_FIELD", flags);
//                               a->end_frame(); }
//   a->close();  // or let it go out of scope
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "povstream/adaptor.h"
#include "povstream/adaptor/comm.hpp"

namespace povstream {

// Bad arguments, a broken parameter file or an unreadable resource. what() is tagged
// "[povstream adaptor rank R] ...".
class AdaptorError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct AdaptorOptions {
  std::string parameter_file;
  std::array<int, 3> domain{0, 0, 0};  // interior cells in x, y, z
  // Physical size of a cell: values without `L` are divided by it. Unset: the parameter file's `dx` (in
  // the solver's block, beside `domain`, as `povstream check` reads it), else 1. Set while the file has
  // another dx: open fails, naming both.
  std::optional<double> dx;
  // tcp://host:5555 or tcp:host:5555; "" -> $POVSTREAM_ENDPOINT -> the povray block's `server`
  std::string endpoint;
};

enum class FrameStatus { Ok, Dropped };

using FrameStats = povstream_frame_stats;

class Adaptor {
 public:
  // Collective over comm. Throws AdaptorError (on every rank alike) if the configuration is unusable.
  // The run's dx is options.dx if set, else the parameter file's, else 1 (see AdaptorOptions::dx).
  static std::unique_ptr<Adaptor> open(const AdaptorOptions& options, std::unique_ptr<adaptor::Comm> comm);
  ~Adaptor();
  Adaptor(const Adaptor&) = delete;
  Adaptor& operator=(const Adaptor&) = delete;

  bool needs_field(std::string_view field) const;
  // Says that in the solver's flag field `flag_field` the flag called `name` is `bits` (nonzero; usually
  // one bit, a mask of several allowed), as waLBerla's FlagField::registerFlag hands them out at run time.
  // A CellField `flag { value NAME; }` of that field then selects the cells with those bits: names compare
  // case-insensitively with underscores ignored (NOSLIP is "NoSlip"), and once the solver names any flag of
  // a field, the built-in names (config::flag_names()) no longer apply to it (see povstream_name_flag).
  // Call it after open and before the field's first put_flags; later it throws, naming the field. Naming a
  // flag again with the same bits changes nothing; with other bits it throws. Throws AdaptorError.
  void name_flag(std::string_view flag_field, std::string_view name, std::uint64_t bits);
  // True if this step is written (step % spacing == 0): put the fields, then end_frame.
  bool begin_frame(std::int64_t step);
  // Copies the cells of `patch` that lie in DensField boxes fed by `field`. Throws AdaptorError on bad
  // arguments; a full queue is not an error (the frame is dropped and counted: frame_dropped()).
  void put_field(std::string_view field, const povstream_patch& patch);
  // Copies, for every CellField fed by the flag field `field` (a CellField without `field` shows
  // "FLAG_FIELD"), which cells of `patch` carry each of its flags; sent only when that changed (see
  // povstream_put_flags). `patch.type` is POVSTREAM_UINT8, UINT16 or UINT32, one component.
  void put_flags(std::string_view field, const povstream_patch& patch);
  // Copies the states of `count` objects this rank owns (see povstream_put_objects). An invalid object is
  // not sent: it is counted (stats().objects_rejected), described in last_objects_error(), and the valid
  // ones travel; nothing is thrown for it. Returns the number rejected. Throws AdaptorError outside a
  // frame or for objects == nullptr with count > 0.
  std::size_t put_objects(const povstream_object* objects, std::size_t count);
  // Why the last put_objects rejected objects ("" if it rejected none): one line per object (at most 8,
  // then how many more), each naming the object's index in the call, its id and the cause.
  const std::string& last_objects_error() const;
  // Hands over one block of fill levels (0 gas .. 1 liquid, FLOAT32 or FLOAT64, one component) for the
  // `freesurface` block, and optionally the solver's interface normals (3 components, the same block).
  // Only the band the surface's mesh reads travels, with a liquid/gas mask of the rest (docs/SCENE.md).
  // Throws AdaptorError on bad arguments or without a freesurface block; a full queue drops the frame.
  void put_fill_levels(const povstream_patch& fill, const povstream_patch* normals = nullptr);
  // True while the open frame is dropped (the queue was full): a put in it took nothing, and the puts
  // after it take nothing either. What the C API's puts return as POVSTREAM_DROPPED.
  bool frame_dropped() const;
  FrameStatus end_frame(FrameStats* stats = nullptr);
  // Valid after close too: then the final counts (frames_delivered as the server confirmed them).
  FrameStats stats() const;
  // Flushes and waits for the server's answer to the last message for at most `close_timeout` (less when
  // the server makes no progress; a server that had answered and dropped the connection is waited for, and
  // the one that comes hears Hello, Config and Bye again), then frees the socket. Warns if the server never
  // answered. Idempotent.
  void close();

  const std::string& endpoint() const;
  int rank() const;

  class Impl;

 private:
  explicit Adaptor(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace povstream
