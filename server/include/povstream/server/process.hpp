#pragma once
// Runs an external program (povray, ffmpeg) in a directory, capturing its output, with a timeout after
// which its whole process group is killed. The program dies with the thread that started it (even on
// kill -9 of this process) and can be cancelled from another thread.
#include <atomic>
#include <chrono>
#include <string>
#include <vector>

namespace povstream::server {

struct ProcessResult {
  int exit_code = -1;  // -1 if it could not start or was killed
  bool timed_out = false;
  bool cancelled = false;  // stopped because *cancel became true
  std::string output;      // stdout and stderr interleaved
};

// When `cancel` becomes true the program's process group gets SIGTERM, and SIGKILL after kTermGrace.
ProcessResult run_process(const std::vector<std::string>& argv, const std::string& cwd,
                          std::chrono::milliseconds timeout, const std::atomic<bool>* cancel = nullptr);

inline constexpr std::chrono::milliseconds kTermGrace{2000};

// Sends `sig` to the process group of every program run_process is running now. Async-signal-safe:
// for a signal handler that must take the children down before _exit.
void signal_children(int sig) noexcept;

}  // namespace povstream::server
