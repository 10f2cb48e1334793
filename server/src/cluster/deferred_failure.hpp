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
