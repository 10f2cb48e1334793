#include "progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace povstream::cli {

Progress::Progress(std::size_t total, std::string verb)
    : Progress(total, std::move(verb), isatty(STDERR_FILENO)) {}

Progress::Progress(std::size_t total, std::string verb, bool tty)
    : total_(total), verb_(std::move(verb)), tty_(tty), start_(clock::now()) {}

void Progress::done(const std::string& what, const std::string& error) {
  std::lock_guard<std::mutex> lock(m_);
  ++n_;
  if (!error.empty()) {
    std::fprintf(stderr, "%serror: %s: %s\n", tty_ ? "\r\033[K" : "", what.c_str(), error.c_str());
    open_ = false;
  }
  show(what, error.empty());
}

void Progress::at(std::size_t n, const std::string& what) {
  std::lock_guard<std::mutex> lock(m_);
  if (n <= n_ && !(tty_ && n == 0)) return;
  n_ = std::min(n, total_);
  show(what, true);
}

void Progress::finish() {
  std::lock_guard<std::mutex> lock(m_);
  if (tty_ && open_) std::fprintf(stderr, "\n");
  open_ = false;
}

void Progress::show(const std::string& what, bool line) {
  const double s = std::chrono::duration<double>(clock::now() - start_).count();
  const double eta = n_ ? s / n_ * (total_ > n_ ? total_ - n_ : 0) : 0;
  if (tty_) {
    const int width = 30,
              filled = static_cast<int>(width * std::min(n_, total_) / std::max<std::size_t>(total_, 1));
    std::fprintf(stderr, "\r\033[K[%s%s] %zu/%zu  %.0f s elapsed, ETA %.0f s",
                 std::string(filled, '#').c_str(), std::string(width - filled, '.').c_str(), n_, total_, s,
                 eta);
    open_ = true;
    if (n_ >= total_) {
      std::fprintf(stderr, "\n");
      open_ = false;
    }
    std::fflush(stderr);
  } else if (line) {
    std::fprintf(stderr, "%s %s (%zu/%zu, ETA %.0f s)\n", verb_.c_str(), what.c_str(), n_, total_, eta);
  }
}

}  // namespace povstream::cli
