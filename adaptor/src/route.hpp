#pragma once
// Which server process the rank speaks to (issue 23): the *front*, the endpoint of its configuration, or
// the one a server named in Ack.redirect (server process 0 of a K-process job sends each rank to the
// process that takes its share of ranks). The rank moves only at a Hello: the courier switches the
// socket's connection right before it hands the first Hello after a move was asked to the socket, so every
// connection's stream starts with a Hello and the messages of a frame never straddle two servers (what
// was queued before that Hello still goes to the old server, which discards it). A rank away from the
// front returns to it when the connection there is lost or that server is counted gone, so that a
// restarted server job assigns it again.
//
// At the front, the courier holds what follows a Hello until that Hello is answered (Courier::deliver): a
// redirect in the answer is then made by the courier itself before anything of the frames went to the
// front, with a copy of that Hello (hold/release), so a rank sent elsewhere at its first Hello loses no
// frame; a redirect that comes later is made at the solver's next Hello, as above.
//
// The courier thread alone changes the route; the solver's thread takes the request to say Hello
// (take_asked: one relaxed load when nothing is asked) and, for its log line, reads where the rank goes.
#include <atomic>
#include <mutex>
#include <optional>
#include <string>

namespace povstream::adaptor {

class Route {
 public:
  // Why the rank is asked to say Hello again.
  enum class Move { None, Redirect, Front };

  explicit Route(std::string front) : front_(front), current_(std::move(front)) {}
  Route(const Route&) = delete;
  Route& operator=(const Route&) = delete;

  // Courier thread. A server named `endpoint` (normalized) as the one to speak to. True if the rank is to
  // move there: not where it speaks, nor where it is about to move. A redirect to the endpoint in use
  // cancels a move not yet made.
  bool redirect(const std::string& endpoint);
  // Courier thread. The server away from the front is lost: back to the front. True if newly asked.
  bool back_to_front();
  // Courier thread: whether the next Hello moves the rank, and the move itself, right before that Hello
  // goes into the socket: returns the endpoint to connect to, which is from then on the one in use.
  bool moving() const { return pending_.has_value(); }
  std::string take_move();
  // Courier thread: whether the pending move is the return to the front after a loss.
  bool returning() const { return returning_; }
  // Courier thread: while held, a move asked is pending but not asked of the solver's thread (take_asked
  // says None); the courier makes it itself after release.
  void hold() { holding_ = true; }
  void release() { holding_ = false; }
  // Courier thread: the move could not be made (the endpoint does not connect); the rank stays at `back`.
  void stay(const std::string& back);
  // Courier thread: the endpoint in use, and whether it is not the front.
  const std::string& current() const { return current_; }
  bool away() const { return current_ != front_; }

  // Any thread. Once per request: why the rank must say Hello again (None: it need not). The latest
  // request wins; a request cancelled before it was taken is None.
  Move take_asked() {
    if (asked_.load(std::memory_order_relaxed) == Move::None) return Move::None;
    return asked_.exchange(Move::None, std::memory_order_acq_rel);
  }
  // Any thread: where the next Hello goes (the pending move's endpoint, else the one in use).
  std::string destination() const;
  const std::string& front() const { return front_; }

 private:
  void ask(std::optional<std::string> to, Move why);

  const std::string front_;
  std::string current_;                 // written under mutex_ by the courier thread
  std::optional<std::string> pending_;  // likewise
  bool returning_ = false;              // the pending move is the return to the front after a loss
  bool holding_ = false;                // see hold()
  mutable std::mutex mutex_;            // for destination() on another thread
  std::atomic<Move> asked_{Move::None};
};

}  // namespace povstream::adaptor
