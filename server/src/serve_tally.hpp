#pragma once
// What the server counts itself (messages, rejections, runs, requests to say hello again) and what the
// runs it has removed counted, and the summary printed when it stops. The live runs count for
// themselves (RunSession::counters); Server::counters adds them.
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <string>

#include "povstream/server/server.hpp"
#include "run_session.hpp"

namespace povstream::server {

// Adds a run's counts to the server's (frames, renders, previews).
void add_to(ServeCounters& c, const RunSessionCounters& s);

class ServeTally {
 public:
  static constexpr std::uint64_t kRejectsLogged = 10;  // in full; after them only every 100th

  // Any thread.
  void message(std::uint64_t bytes);  // one message read (its bytes, not counting the routing id)
  // Counts a refused message and logs why: the first kRejectsLogged in full, then every 100th, so that a
  // flood cannot drown the log (the summary has the total).
  void reject(const std::string& why);
  std::uint64_t resend_requested();  // returns how many so far
  void run_started();
  void run_resumed();
  // A run's session leaves the server: what it counted stays in the totals.
  void add(const RunSessionCounters& c);
  void not_written(std::size_t frames);  // frames still incomplete when the server stopped
  ServeCounters counters() const;        // the totals above, without the live runs

  struct SummaryContext {
    bool interrupted = false;
    bool curve = false;       // CURVE is on: the refused connections are worth a word
    std::string out;          // --out, for the command that renders what was not rendered
    std::string preview_dir;  // --preview ("": no previews)
  };
  // The lines printed at the end: `c` is every count, the live runs' included (Server::counters).
  void log_summary(const ServeCounters& c, const SummaryContext& ctx) const;

 private:
  mutable std::mutex mutex_;
  ServeCounters counters_;
  std::size_t not_written_ = 0;     // frames not written at shutdown
  std::uint64_t not_rendered_ = 0;  // renders the removed runs did not do
};

}  // namespace povstream::server
