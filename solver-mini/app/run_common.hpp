#pragma once
// What lbm-mini's two kinds of run share (flow_run.cpp: walls, inflow, obstacles, moving spheres;
// free_surface_run.cpp: the breaking dam): the exit codes, rank 0's messages, the adaptor's opening, the
// time loop and the field dump.
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "field_sink.hpp"
#include "lbm_block.hpp"

namespace lbm_mini {

// povstream's convention: 0 ok, 1 runtime failure, 2 usage or configuration error; and 3 when the
// simulation itself went unstable (a runtime failure of its own kind, so scripts can tell it apart).
inline constexpr int kExitOk = 0, kExitRuntime = 1, kExitUsage = 2, kExitUnstable = 3;

// Only rank 0 speaks: progress on stdout, problems on stderr after "lbm-mini: ", each flushed at once.
class Printer {
 public:
  explicit Printer(int rank) : rank_(rank) {}
  int rank() const { return rank_; }
  void say(const std::string& s) const;
  void complain(const std::string& s) const;

 private:
  int rank_;
};

// The povstream adaptor when the file has a povray block; without one nullptr, and the run goes on
// without visualization (said). nullopt when it cannot be opened (said): the run's configuration or
// endpoint, a usage error.
std::optional<std::unique_ptr<FieldSink>> open_sink(const std::string& parameter_file, bool has_povray,
                                                    const int domain[3], const Printer& out);

// "lbm-mini: streaming FIELD_DENS ..." with the name of each stream that is on, or `none` after
// "streaming" when none is.
std::string streaming_line(const std::vector<std::pair<bool, const char*>>& streams, const char* none);

// "  frames delivered N dropped M  adaptor T ms/frame": the sink's part of a progress line.
std::string sink_progress(const FieldSink& sink);

// Million lattice updates per second since the previous progress line, timed when asked.
class Throughput {
 public:
  Throughput(double cells, double t_start) : cells_(cells), t_last_(t_start) {}
  double mlups(std::int64_t step);

 private:
  double cells_, t_last_;
  std::int64_t step_last_ = 0;
};

// A run's part of the time loop.
struct StepWork {
  std::function<void(std::int64_t step)> step;           // one time step, and its frame if the sink takes one
  std::function<std::optional<std::string>()> unstable;  // why the run must stop, if it must
  std::function<std::string(std::int64_t step, Throughput& rate)> progress;  // the progress line
};

struct LoopEnd {
  int exit_code = kExitOk;  // kExitUnstable if a check stopped the run
  double seconds = 0;       // the loop's wall time
  bool aborted = false;     // a step threw: MPI_Abort was called, return kExitRuntime
};

// Steps 1 .. settings.timesteps: each step's work, the stability check every check_every steps and a
// progress line every progress_every steps (both at the last step too), each step paced to step_time.
// A step that throws (an adaptor call failed on this rank) aborts the job: the other ranks may already
// wait in the next halo exchange.
LoopEnd run_steps(const RunSettings& settings, double cells, const Printer& out, const StepWork& work);

// --dump-fields: rank 0 writes PREFIX<suffix> for each field, raw little-endian float64, x fastest (what
// the solver's gather returns). False, said, if a file could not be written.
bool dump_fields(const std::string& prefix,
                 const std::vector<std::pair<const char*, const std::vector<double>*>>& fields,
                 const Printer& out);

}  // namespace lbm_mini
