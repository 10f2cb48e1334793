#pragma once
// Progress of long work (render, movie) on stderr: on a terminal one line rewritten in place (\r), with a
// bar, the count and the time left; otherwise (a log file, a pipe) plain lines, one per step.
#include <chrono>
#include <cstddef>
#include <mutex>
#include <string>

namespace povstream::cli {

class Progress {
 public:
  // `verb` starts the plain lines: "rendered png/Cam0_3.png (4/12, ETA 3 s)".
  Progress(std::size_t total, std::string verb);
  Progress(std::size_t total, std::string verb, bool tty);
  // One more item done (error: "" or why it failed; failures are printed as lines of their own).
  void done(const std::string& what, const std::string& error = "");
  // `n` items done so far (work that reports a count, like ffmpeg's frames): a plain line only when n grew.
  void at(std::size_t n, const std::string& what);
  // Ends the terminal line (once); nothing in plain mode.
  void finish();
  bool tty() const { return tty_; }

 private:
  using clock = std::chrono::steady_clock;
  void show(const std::string& what, bool line);  // under m_
  std::mutex m_;
  std::size_t total_, n_ = 0;
  std::string verb_;
  bool tty_, open_ = false;
  clock::time_point start_;
};

}  // namespace povstream::cli
