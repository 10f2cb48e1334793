#pragma once
// Gathers each frame from all ranks. A frame is complete when every rank's end-of-frame has arrived
// and every payload it announced (of every kind) is there. Frames a rank dropped are discarded at once
// (they can never complete); at most `max_pending` frames wait, older incomplete ones are given up when
// that is exceeded. Their payloads' bytes are capped too (`max_bytes`): beyond it the oldest frames are
// given up, the newest too if it alone exceeds it, so no peer can make the server hold more.
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "povstream/server/frame.hpp"

namespace povstream::server {

struct AssemblerCounters {
  std::uint64_t completed = 0;
  std::uint64_t dropped_by_ranks = 0;  // some rank said it dropped the frame
  std::uint64_t abandoned = 0;         // incomplete when too many frames were pending
  std::uint64_t inconsistent = 0;      // payload count differs from what the end-of-frame announced
  std::uint64_t discarded = 0;         // given up by the caller (discard)
};

// The default cap on the bytes of the payloads of the frames pending (docs/RELIABILITY.md).
inline constexpr std::uint64_t kMaxPendingBytes = std::uint64_t(4) << 30;

class FrameAssembler {
 public:
  explicit FrameAssembler(std::size_t max_pending = 16, std::uint64_t max_bytes = kMaxPendingBytes)
      : max_pending_(max_pending), max_bytes_(max_bytes) {}

  void set_ranks(int ranks) { ranks_ = ranks; }
  int ranks() const { return ranks_; }

  void add_payload(std::uint64_t frame, Payload payload);
  // Returns the frame if this end-of-frame completed it. `why_not` explains a discarded frame.
  // `rank_complete` (if given) says whether this rank's part of the frame arrived whole: not dropped,
  // every payload it announced here, the frame not given up before.
  std::optional<CompleteFrame> end_of_frame(int rank, std::uint64_t frame, std::int64_t step,
                                            std::uint32_t messages, bool dropped, std::string* why_not,
                                            bool* rank_complete = nullptr);
  // Gives a frame up (its later payloads are ignored). False if it was already complete or given up.
  bool discard(std::uint64_t frame);
  // Frames pending that hold a part (payload or end-of-frame) of `rank`.
  std::vector<std::uint64_t> frames_of(int rank) const;

  std::size_t pending() const { return pending_.size(); }
  std::uint64_t pending_bytes() const { return bytes_; }
  const AssemblerCounters& counters() const { return counters_; }
  // Frames that were given up since the last call (for logging).
  std::vector<std::uint64_t> take_abandoned();
  // Of those, the frames given up because the pending bytes exceeded max_bytes (also in take_abandoned).
  std::vector<std::uint64_t> take_over_bytes();

 private:
  struct Pending {
    std::int64_t step = 0;
    std::map<PayloadKind, std::vector<Payload>> payloads;
    std::map<int, std::uint32_t> announced;  // rank -> messages it said it sent
    std::map<int, std::uint32_t> received;   // rank -> payloads that arrived
    std::set<int> dropped_by;
    std::uint64_t bytes = 0;  // of its payloads
  };
  void finish(std::uint64_t frame);
  void enforce_bound();

  std::size_t max_pending_;
  std::uint64_t max_bytes_;
  std::uint64_t bytes_ = 0;  // of every pending frame's payloads
  int ranks_ = 0;
  std::map<std::uint64_t, Pending> pending_;
  std::set<std::uint64_t> finished_;  // completed or discarded: late payloads are ignored
  std::vector<std::uint64_t> abandoned_, over_bytes_;
  AssemblerCounters counters_;
};

}  // namespace povstream::server
