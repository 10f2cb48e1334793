#pragma once
// Gathers each frame from all ranks. A frame is complete when every rank's end-of-frame has arrived
// and every payload it announced (of every kind) is there. Frames a rank dropped are discarded at once
// (they can never complete).
//
// A frame that cannot complete is closed with what arrived (a ClosedFrame: the parts of the ranks whose
// end-of-frame and payloads are all in; a rank's payloads without its end-of-frame are left out):
//   - as soon as every rank it still waits for has its part in: ranks the caller says are not waited for
//     (set_waited: silent, said Bye, refused) and ranks that never said hello (set_absent);
//   - when it is still pending `timeout` after its first message (expire, on the caller's clock);
//   - when more than `max_pending` frames are pending: the oldest, unless a rank it waits for has not
//     reached it yet (after a stall, ranks that dropped frames run ahead in frame numbers: the others'
//     parts are still on the way; the byte cap and the timeouts bound that wait);
//   - when a later frame closes: every rank whose part of the later frame is in has sent all it will send
//     of the earlier ones (a rank sends its frames in order), so what is missing there cannot come any
//     more (it was lost on a connection that broke).
// So frames close in frame order. Their payloads' bytes are capped too (`max_bytes`): beyond it the oldest
// frames are given up (discarded, not written), the newest too if it alone exceeds it, so no peer can make
// the server hold more.
#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <unordered_map>
#include <vector>

#include "povstream/server/frame.hpp"

namespace povstream::server {

struct AssemblerCounters {
  std::uint64_t completed = 0;
  std::uint64_t dropped_by_ranks = 0;  // some rank said it dropped the frame
  std::uint64_t abandoned = 0;         // closed incomplete when too many frames were pending
  std::uint64_t inconsistent = 0;      // payload count differs from what the end-of-frame announced
  std::uint64_t discarded = 0;         // given up by the caller (discard)
  std::uint64_t timed_out = 0;         // closed incomplete by expire
  std::uint64_t unwaited = 0;          // closed incomplete: the ranks missing are not waited for
  std::uint64_t overtaken = 0;         // closed incomplete: a later frame closed first
};

// A frame closed before every rank's part was in.
struct ClosedFrame {
  enum class Why { NotWaitedFor, Timeout, Bound, Overtaken };
  CompleteFrame frame;  // complete == false; ranks_heard = the ranks whose part is in it
  Why why = Why::Timeout;
  std::vector<int> missing;  // the first (at most kNamed) ranks whose part is not in it, ascending
  std::uint64_t missing_count = 0;
  std::vector<int> partial;  // of the missing, ranks of which some payloads had arrived (left out)
  std::string discard;       // not "": the frame cannot be used (why), e.g. a rank's payloads missing
  bool empty = false;        // discarded because no rank's part of it arrived whole (and nothing else)
  static constexpr std::size_t kNamed = 16;
};

// The default cap on the bytes of the payloads of the frames pending (docs/RELIABILITY.md).
inline constexpr std::uint64_t kMaxPendingBytes = std::uint64_t(4) << 30;

class FrameAssembler {
 public:
  using Clock = std::chrono::steady_clock;
  explicit FrameAssembler(std::size_t max_pending = 16, std::uint64_t max_bytes = kMaxPendingBytes)
      : max_pending_(max_pending), max_bytes_(max_bytes) {}

  // The run has `ranks` ranks; this assembler gathers the parts of `count` of them from `first` on (a
  // server process of a K-process job: its share; default all). A frame is complete when those are in;
  // its CompleteFrame says ranks = the run's, ranks_heard = the share's ranks heard.
  void set_ranks(int ranks) { set_ranks(ranks, 0, ranks); }
  void set_ranks(int ranks, int first, int count) {
    ranks_ = ranks;
    first_ = first;
    count_ = count;
  }
  int ranks() const { return ranks_; }
  // Opens `frame` (if it is not finished): a server process of a K-process job whose ranks sent nothing of a
  // frame the others have; it closes as any frame does (its ranks' parts, the timeouts).
  void expect(std::uint64_t frame);

  void add_payload(std::uint64_t frame, Payload payload);
  // Returns the frame if this end-of-frame completed it (every rank's part). `why_not` explains a
  // discarded frame. `rank_complete` (if given) says whether this rank's part of the frame arrived whole:
  // not dropped, every payload it announced here, the frame not given up before. A frame this closes
  // without every rank (the others are not waited for) goes to take_closed().
  std::optional<CompleteFrame> end_of_frame(int rank, std::uint64_t frame, std::int64_t step,
                                            std::uint32_t messages, bool dropped, std::string* why_not,
                                            bool* rank_complete = nullptr);
  // Gives a frame up (its later payloads are ignored). False if it was already complete or given up.
  bool discard(std::uint64_t frame);
  // Frames pending that hold a part (payload or end-of-frame) of `rank`.
  std::vector<std::uint64_t> frames_of(int rank) const;

  // Whether frames wait for this rank's part (default: yes). Not waiting closes every pending frame
  // whose other parts are in.
  void set_waited(int rank, bool waited);
  // Ranks that never said hello and are not waited for (they can have sent nothing).
  void set_absent(int count);
  // Frames whose first message came before the first call of expire are stamped with its `now`.
  // Closes the frames pending for `timeout` or longer.
  void expire(Clock::time_point now, Clock::duration timeout);
  // The caller's clock stood still for `d` (it could not read its socket): pending frames are that much
  // younger.
  void shift(Clock::duration d);

  std::size_t pending() const { return pending_.size(); }
  std::uint64_t pending_bytes() const { return bytes_; }
  const AssemblerCounters& counters() const { return counters_; }
  // Frames closed without every rank's part since the last call, in the order they closed.
  std::vector<ClosedFrame> take_closed();
  bool has_closed() const { return !closed_.empty(); }
  // Frames given up because the pending bytes exceeded max_bytes, since the last call.
  std::vector<std::uint64_t> take_over_bytes();

 private:
  struct Pending {
    std::int64_t step = 0;
    std::map<PayloadKind, std::vector<Payload>> payloads;
    std::map<int, std::uint32_t> announced;  // rank -> messages it said it sent
    std::map<int, std::uint32_t> received;   // rank -> payloads that arrived
    std::set<int> dropped_by;
    bool stamped = false;
    Clock::time_point opened{};
    std::uint64_t bytes = 0;  // of its payloads
  };
  using Iter = std::map<std::uint64_t, Pending>::iterator;
  bool finished(std::uint64_t frame) const { return frame < floor_ || finished_.count(frame); }
  void finish(std::uint64_t frame);
  Pending& open(std::uint64_t frame);
  bool ready(const Pending& p) const;                // every rank waited for has its part in
  std::string inconsistent(const Pending& p) const;  // "" or the first rank short of payloads
  void close(Iter it, ClosedFrame::Why why);         // to closed_, with what arrived
  void close_ready();
  void close_before(std::uint64_t frame);  // the pending frames before it, to closed_
  void enforce_bound();
  void saw(int rank, std::uint64_t frame);  // the newest frame a rank has sent a part of
  bool awaits_rank_behind(std::uint64_t frame, const Pending& p) const;

  std::size_t max_pending_;
  std::uint64_t max_bytes_;
  std::uint64_t bytes_ = 0;  // of every pending frame's payloads
  int ranks_ = 0;
  int first_ = 0, count_ = 0;  // the ranks gathered here: [first_, first_ + count_)
  std::map<std::uint64_t, Pending> pending_;
  std::set<std::uint64_t> finished_;  // completed or discarded: late payloads are ignored
  std::uint64_t floor_ = 0;           // and every frame below this one (no longer remembered one by one)
  std::set<int> unwaited_;
  int absent_ = 0;
  bool has_now_ = false;
  Clock::time_point now_{};
  std::vector<ClosedFrame> closed_;
  std::vector<std::uint64_t> over_bytes_;
  std::unordered_map<int, std::uint64_t> newest_;  // rank -> the newest frame it sent a part of
  AssemblerCounters counters_;
};

}  // namespace povstream::server
