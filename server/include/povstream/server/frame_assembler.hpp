#pragma once
// Gathers each frame from all ranks. A frame is complete when every rank's end-of-frame has arrived
// and every patch it announced is there. Frames a rank dropped are discarded at once (they can never
// complete); at most `max_pending` frames wait, older incomplete ones are given up when that is exceeded.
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
  std::uint64_t inconsistent = 0;      // patch count differs from what the end-of-frame announced
};

class FrameAssembler {
 public:
  explicit FrameAssembler(std::size_t max_pending = 16) : max_pending_(max_pending) {}

  void set_ranks(int ranks) { ranks_ = ranks; }
  int ranks() const { return ranks_; }

  void add_patch(std::uint64_t frame, PatchData patch);
  // Returns the frame if this end-of-frame completed it. `why_not` explains a discarded frame.
  std::optional<CompleteFrame> end_of_frame(int rank, std::uint64_t frame, std::int64_t step,
                                            std::uint32_t patches, bool dropped, std::string* why_not);

  std::size_t pending() const { return pending_.size(); }
  const AssemblerCounters& counters() const { return counters_; }
  // Frames that were given up since the last call (for logging).
  std::vector<std::uint64_t> take_abandoned();

 private:
  struct Pending {
    std::int64_t step = 0;
    std::vector<PatchData> patches;
    std::map<int, std::uint32_t> announced;  // rank -> patches it said it sent
    std::map<int, std::uint32_t> received;   // rank -> patches that arrived
    std::set<int> dropped_by;
  };
  void enforce_bound();

  std::size_t max_pending_;
  int ranks_ = 0;
  std::map<std::uint64_t, Pending> pending_;
  std::set<std::uint64_t> finished_;  // completed or discarded: late patches are ignored
  std::vector<std::uint64_t> abandoned_;
  AssemblerCounters counters_;
};

}  // namespace povstream::server
