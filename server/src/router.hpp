#pragma once
// Which run a message belongs to. Messages are routed by their header's run id, not by the connection
// they came on: a rank that reconnects comes on a new connection in the same run. The Router holds the
// live runs' sessions and remembers the runs that finished (every rank said Bye), so that a late message
// of one is refused instead of starting it again; the first run added is the server's first run
// (--exit-after-run waits for it).
// Not thread-safe: the ingest thread changes it, and Server::counters reads it, under the server's lock.
#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <vector>

#include "run_session.hpp"

namespace povstream::server {

class Router {
 public:
  static constexpr std::size_t kFinishedKept = 4096;  // run ids remembered as finished, the newest

  explicit Router(std::size_t max_runs) : max_runs_(max_runs) {}

  RunSession* find(std::uint64_t run_id) const;  // a live run's session, or nullptr
  bool finished(std::uint64_t run_id) const;
  bool full() const { return live_.size() >= max_runs_; }  // a new run is refused
  std::size_t max_runs() const { return max_runs_; }
  std::size_t size() const { return live_.size(); }
  std::optional<std::uint64_t> first_run() const { return first_run_; }

  void add(std::unique_ptr<RunSession> session);  // by its run id
  // Removes a run's session; `finished`: every rank said Bye, and the run is remembered as finished.
  std::unique_ptr<RunSession> remove(std::uint64_t run_id, bool finished);
  std::vector<std::unique_ptr<RunSession>> remove_all();

  template <typename F>
  void for_each(F f) const {
    for (const auto& [id, s] : live_) f(*s);
  }

 private:
  std::size_t max_runs_;
  std::map<std::uint64_t, std::unique_ptr<RunSession>> live_;  // by run id
  std::set<std::uint64_t> finished_;
  std::deque<std::uint64_t> finished_order_;  // oldest first: forgotten first
  std::optional<std::uint64_t> first_run_;
};

}  // namespace povstream::server
