#pragma once
// The backends of the render queue (render_pool.hpp): one attempt of one job, run to its end.
#include <atomic>
#include <string>
#include <vector>

#include "povstream/server/render_pool.hpp"

namespace povstream::server::detail {

// png/.Cam<N>_<frame>.<pid>.tmp.png: POV-Ray's output until the render succeeded.
std::string temporary_png(const RenderJob& job);
// The povray command line for `job` (run in the output directory).
std::vector<std::string> povray_argv(const RenderJob& job, const RenderSettings& s,
                                     const std::string& output);
// POV-Ray's lines that matter (errors, the file and line they name), " | "-joined; the tail if none.
std::string error_lines(const std::string& output);
std::string join_command(const std::vector<std::string>& argv);
// Empty if `path` is a whole PNG (its signature first, its IEND chunk last), else what is wrong. A
// picture is renamed into view only when whole: POV-Ray that ran out of space, or was killed, may
// leave a truncated one.
std::string png_problem(const std::string& path);
// Removes POV-Ray's temporary picture and the .pov-state it keeps beside it (for +C) when stopped.
void remove_temporary_png(const std::string& path);

RenderOutcome render_local(const std::string& out_dir, const RenderJob& job, const RenderSettings& s,
                           const std::atomic<bool>* cancel);
RenderOutcome render_slurm(const std::string& out_dir, const RenderJob& job, const RenderSettings& s,
                           const SlurmSettings& slurm, const std::atomic<bool>& cancel);

}  // namespace povstream::server::detail
