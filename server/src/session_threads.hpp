#pragma once
// The runs being closed: a run whose ranks all said Bye (or that went silent) is flushed (its frames
// written, its renders done) on a thread of its own, so that the ingest thread goes on serving the other
// runs; once it is done the ingest thread joins the thread and removes the session.
// Not thread-safe: the ingest thread changes it, and Server::counters reads it, under the server's lock
// (start, take_joined); joining needs no lock.
#include <atomic>
#include <memory>
#include <thread>
#include <vector>

#include "run_session.hpp"

namespace povstream::server {

class SessionThreads {
 public:
  SessionThreads() = default;
  SessionThreads(const SessionThreads&) = delete;
  SessionThreads& operator=(const SessionThreads&) = delete;
  ~SessionThreads();  // waits for every session still closing

  // Closes `session` on a thread of its own (RunSession::close(false)).
  void start(std::unique_ptr<RunSession> session);
  // Joins the threads whose session has closed (all: waits for every one to close).
  void join_closed(bool all);
  // Removes the sessions join_closed joined and returns them (their counts are still to be kept).
  std::vector<std::unique_ptr<RunSession>> take_joined();

  template <typename F>
  void for_each(F f) const {
    for (const auto& c : closing_) f(*c->session);
  }

 private:
  struct Closing {
    std::unique_ptr<RunSession> session;
    std::thread thread;
    std::atomic<bool> done{false};  // the thread has closed the session
    bool joined = false;
  };
  std::vector<std::unique_ptr<Closing>> closing_;
};

}  // namespace povstream::server
