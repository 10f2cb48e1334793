#include "povstream/server/frame_assembler.hpp"

namespace povstream::server {

void FrameAssembler::add_payload(std::uint64_t frame, Payload payload) {
  if (finished_.count(frame)) return;  // a late part of a frame already given up
  Pending& p = pending_[frame];
  ++p.received[payload.rank];
  p.bytes += payload.bytes();
  bytes_ += payload.bytes();
  auto& of_kind = p.payloads[payload.kind];
  of_kind.push_back(std::move(payload));
  enforce_bound();
}

void FrameAssembler::finish(std::uint64_t frame) {
  if (const auto it = pending_.find(frame); it != pending_.end()) {
    bytes_ -= it->second.bytes;
    pending_.erase(it);
  }
  finished_.insert(frame);
  // Remember only recent frames: ranks never send parts of frames far behind the newest one.
  while (finished_.size() > 4 * max_pending_ + 64) finished_.erase(finished_.begin());
}

std::optional<CompleteFrame> FrameAssembler::end_of_frame(int rank, std::uint64_t frame, std::int64_t step,
                                                          std::uint32_t messages, bool dropped,
                                                          std::string* why_not, bool* rank_complete) {
  if (rank_complete) *rank_complete = false;
  if (finished_.count(frame)) return std::nullopt;
  Pending& p = pending_[frame];
  p.step = step;
  p.announced[rank] = messages;
  if (dropped) p.dropped_by.insert(rank);
  const auto got_of = [&](int r) -> std::uint32_t {
    const auto it = p.received.find(r);
    return it == p.received.end() ? 0 : it->second;
  };
  // A rank's payloads precede its end-of-frame on its connection: its part is whole now or never.
  if (rank_complete) *rank_complete = !dropped && got_of(rank) == messages;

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
    const std::uint32_t got = got_of(r);
    if (got != n) {
      if (why_not)
        *why_not = "rank " + std::to_string(r) + " announced " + std::to_string(n) + " payloads, " +
                   std::to_string(got) + " arrived";
      ++counters_.inconsistent;
      finish(frame);
      return std::nullopt;
    }
  }
  CompleteFrame done;
  done.frame = frame;
  done.step = p.step;
  done.payloads = std::move(p.payloads);
  ++counters_.completed;
  finish(frame);
  return done;
}

bool FrameAssembler::discard(std::uint64_t frame) {
  if (finished_.count(frame)) return false;
  ++counters_.discarded;
  finish(frame);
  return true;
}

std::vector<std::uint64_t> FrameAssembler::frames_of(int rank) const {
  std::vector<std::uint64_t> out;
  for (const auto& [f, p] : pending_)
    if (p.announced.count(rank) || p.received.count(rank)) out.push_back(f);
  return out;
}

void FrameAssembler::enforce_bound() {
  while (!pending_.empty() && (pending_.size() > max_pending_ || bytes_ > max_bytes_)) {
    const std::uint64_t oldest = pending_.begin()->first;
    if (pending_.size() <= max_pending_) over_bytes_.push_back(oldest);
    bytes_ -= pending_.begin()->second.bytes;
    pending_.erase(pending_.begin());
    finished_.insert(oldest);
    abandoned_.push_back(oldest);
    ++counters_.abandoned;
  }
}

std::vector<std::uint64_t> FrameAssembler::take_over_bytes() {
  std::vector<std::uint64_t> out;
  out.swap(over_bytes_);
  return out;
}

std::vector<std::uint64_t> FrameAssembler::take_abandoned() {
  std::vector<std::uint64_t> out;
  out.swap(abandoned_);
  return out;
}

}  // namespace povstream::server
