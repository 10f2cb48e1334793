#pragma once
// A stage's own files (one process's df3s, a rank's include) are written between collectives: a process
// whose write fails must not leave the others waiting in the next collective. With K processes the first
// failure is kept, the stage goes on with its collectives, and at its end every process throws it (the
// others a message that names it as another's). One process throws at once, as a stage always has.
#include <exception>
#include <stdexcept>
#include <string>
#include <utility>

#include "povstream/server/cluster/comm.hpp"

namespace povstream::server::cluster {

// Runs one process's own step between two collectives (what it computes from what it holds). With K
// processes a std::exception there is not thrown at once: every process learns, in one collective, that
// some process failed, and then every process throws (the failing one its own error, the others one that
// names it as another's), so none waits in the next collective for one that left. One process: the
// step's exception as it is.
template <class F>
void together(Comm& c, F&& step) {
  if (c.size() == 1) return std::forward<F>(step)();
  std::string error;
  try {
    std::forward<F>(step)();
  } catch (const std::exception& e) {
    error = e.what();
    if (error.empty()) error = "a step failed";
  }
  if (c.all(error.empty())) return;
  throw std::runtime_error(error.empty() ? "another server process failed in this stage" : error);
}

class DeferredFailure {
 public:
  explicit DeferredFailure(Comm& c) : comm_(c) {}
  // Runs `write` unless an earlier one failed; with K processes a std::exception is kept, not thrown.
  template <class F>
  void run(F&& write) {
    if (comm_.size() == 1) return std::forward<F>(write)();
    if (!error_.empty()) return;
    try {
      std::forward<F>(write)();
    } catch (const std::exception& e) {
      error_ = e.what();
      if (error_.empty()) error_ = "a write failed";
    }
  }
  // Collective (K processes): throws std::runtime_error on every process when any process's write failed.
  void throw_if_any() {
    if (comm_.size() == 1 || comm_.all(error_.empty())) return;
    throw std::runtime_error(error_.empty() ? "another server process could not write its files" : error_);
  }

 private:
  Comm& comm_;
  std::string error_;
};

}  // namespace povstream::server::cluster
