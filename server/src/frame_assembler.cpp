#include "povstream/server/frame_assembler.hpp"

namespace povstream::server {

void FrameAssembler::add_patch(std::uint64_t frame, PatchData patch) {
  if (finished_.count(frame)) return;  // a late part of a frame already given up
  Pending& p = pending_[frame];
  ++p.received[patch.rank];
  p.patches.push_back(std::move(patch));
  enforce_bound();
}

std::optional<CompleteFrame> FrameAssembler::end_of_frame(int rank, std::uint64_t frame, std::int64_t step,
                                                          std::uint32_t patches, bool dropped,
                                                          std::string* why_not) {
  if (finished_.count(frame)) return std::nullopt;
  Pending& p = pending_[frame];
  p.step = step;
  p.announced[rank] = patches;
  if (dropped) p.dropped_by.insert(rank);

  auto finish = [&](std::uint64_t f) {
    pending_.erase(f);
    finished_.insert(f);
    // Remember only recent frames: ranks never send parts of frames far behind the newest one.
    while (finished_.size() > 4 * max_pending_ + 64) finished_.erase(finished_.begin());
  };

  if (!p.dropped_by.empty()) {
    if (why_not) {
      std::string ranks;
      for (int r : p.dropped_by) ranks += (ranks.empty() ? "" : ",") + std::to_string(r);
      *why_not = "dropped by rank(s) " + ranks + " (their queue was full)";
    }
    ++counters_.dropped_by_ranks;
    finish(frame);
    return std::nullopt;
  }
  if (ranks_ <= 0 || static_cast<int>(p.announced.size()) < ranks_) {
    enforce_bound();
    return std::nullopt;
  }
  for (const auto& [r, n] : p.announced) {
    const std::uint32_t got = p.received.count(r) ? p.received.at(r) : 0;
    if (got != n) {
      if (why_not)
        *why_not = "rank " + std::to_string(r) + " announced " + std::to_string(n) + " patches, " +
                   std::to_string(got) + " arrived";
      ++counters_.inconsistent;
      finish(frame);
      return std::nullopt;
    }
  }
  CompleteFrame done{frame, p.step, std::move(p.patches)};
  ++counters_.completed;
  finish(frame);
  return done;
}

void FrameAssembler::enforce_bound() {
  while (pending_.size() > max_pending_) {
    const std::uint64_t oldest = pending_.begin()->first;
    pending_.erase(pending_.begin());
    finished_.insert(oldest);
    abandoned_.push_back(oldest);
    ++counters_.abandoned;
  }
}

std::vector<std::uint64_t> FrameAssembler::take_abandoned() {
  std::vector<std::uint64_t> out;
  out.swap(abandoned_);
  return out;
}

}  // namespace povstream::server
