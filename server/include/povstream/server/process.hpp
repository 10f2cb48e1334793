#pragma once
// Runs an external program (povray, ffmpeg) in a directory, capturing its output, with a timeout after
// which its whole process group is killed.
#include <chrono>
#include <string>
#include <vector>

namespace povstream::server {

struct ProcessResult {
  int exit_code = -1;  // -1 if it could not start or was killed
  bool timed_out = false;
  std::string output;  // stdout and stderr interleaved
};

ProcessResult run_process(const std::vector<std::string>& argv, const std::string& cwd,
                          std::chrono::milliseconds timeout);

}  // namespace povstream::server
