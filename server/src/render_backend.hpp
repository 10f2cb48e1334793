#pragma once
// The backends of the render queue (render_pool.hpp): one attempt of one job, run to its end. The
// preview lane (preview.hpp) renders through the same command line and the same local run.
#include <atomic>
#include <chrono>
#include <string>
#include <vector>

#include "povstream/server/render_pool.hpp"

namespace povstream::server::detail {

// png/.Cam<N>_<frame>.<pid>.tmp.png: POV-Ray's output until the render succeeded.
std::string temporary_png(const RenderJob& job);
// The povray command line for `job` (run in the output directory): `scene` (default: the job's
// Cam<N>.pov) into `output`, both relative to the output directory.
std::vector<std::string> povray_argv(const RenderJob& job, const RenderSettings& s, const std::string& output,
                                     const std::string& scene = {});
// POV-Ray's lines that matter (errors, the file and line they name, with the lines POV-Ray wraps them
// onto), " | "-joined; the tail if none.
std::string error_lines(const std::string& output);
std::string join_command(const std::vector<std::string>& argv);
// Empty if `path` is a whole PNG (its signature first, its IEND chunk last), else what is wrong. A
// picture is renamed into view only when whole: POV-Ray that ran out of space, or was killed, may
// leave a truncated one.
std::string png_problem(const std::string& path);
// Removes POV-Ray's temporary picture and the .pov-state it keeps beside it (for +C) when stopped.
void remove_temporary_png(const std::string& path);

// Runs `argv` (a povray command line writing `picture`, relative to out_dir) in out_dir, here, until it
// ends, times out or `cancel` becomes true. COMPLETED leaves the whole picture at `picture`; any other
// state removes it (and POV-Ray's .pov-state) and says why in `error`.
RenderOutcome run_povray(const std::string& out_dir, const std::vector<std::string>& argv,
                         const std::string& picture, std::chrono::milliseconds timeout,
                         const std::atomic<bool>* cancel);
// One render of the queue's local backend: run_povray, then the picture renamed into png/.
RenderOutcome render_local(const std::string& out_dir, const RenderJob& job, const RenderSettings& s,
                           const std::atomic<bool>* cancel);
RenderOutcome render_slurm(const std::string& out_dir, const RenderJob& job, const RenderSettings& s,
                           const SlurmSettings& slurm, const std::atomic<bool>& cancel);

}  // namespace povstream::server::detail
