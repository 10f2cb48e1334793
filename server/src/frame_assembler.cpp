#include "povstream/server/frame_assembler.hpp"

#include <algorithm>

namespace povstream::server {

FrameAssembler::Pending& FrameAssembler::open(std::uint64_t frame) {
  const auto [it, fresh] = pending_.try_emplace(frame);
  if (fresh && has_now_) {
    // The clock of the caller's last expire: at most one of its ticks early, and no clock read per frame.
    it->second.stamped = true;
    it->second.opened = now_;
  }
  return it->second;
}

void FrameAssembler::add_payload(std::uint64_t frame, Payload payload) {
  if (finished(frame)) return;  // a late part of a frame already given up
  Pending& p = open(frame);
  saw(payload.rank, frame);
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
  // Remember only recent frames one by one: ranks never send parts of frames far behind the newest one,
  // and a part that old (a rank that was stopped for long) belongs to a frame closed long ago.
  // Never past a frame still pending: its late parts must still count.
  while (finished_.size() > 4 * max_pending_ + 64 &&
         (pending_.empty() || *finished_.begin() < pending_.begin()->first)) {
    floor_ = std::max(floor_, *finished_.begin() + 1);
    finished_.erase(finished_.begin());
  }
}

std::optional<CompleteFrame> FrameAssembler::end_of_frame(int rank, std::uint64_t frame, std::int64_t step,
                                                          std::uint32_t messages, bool dropped,
                                                          std::string* why_not, bool* rank_complete) {
  if (rank_complete) *rank_complete = false;
  if (finished(frame)) return std::nullopt;
  Pending& p = open(frame);
  saw(rank, frame);
  p.step = step;
  p.announced[rank] = messages;
  if (dropped) p.dropped_by.insert(rank);
  const auto it = p.received.find(rank);
  const std::uint32_t got = it == p.received.end() ? 0 : it->second;
  // A rank's payloads precede its end-of-frame on its connection: its part is whole now or never.
  if (rank_complete) *rank_complete = !dropped && got == messages;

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
  if (ranks_ <= 0 || static_cast<int>(p.announced.size()) < count_) {
    if (ready(p))
      close(pending_.find(frame), ClosedFrame::Why::NotWaitedFor);
    else
      enforce_bound();
    return std::nullopt;
  }
  close_before(frame);
  Pending& all = pending_.at(frame);
  if (const std::string bad = inconsistent(all); !bad.empty()) {
    if (why_not) *why_not = bad;
    ++counters_.inconsistent;
    finish(frame);
    return std::nullopt;
  }
  Pending& whole = all;
  CompleteFrame done;
  done.frame = frame;
  done.step = whole.step;
  done.ranks = ranks_;
  done.ranks_heard = count_;
  done.complete = true;
  done.payloads = std::move(whole.payloads);
  ++counters_.completed;
  finish(frame);
  return done;
}

std::string FrameAssembler::inconsistent(const Pending& p) const {
  for (const auto& [r, n] : p.announced) {
    const auto it = p.received.find(r);
    const std::uint32_t got = it == p.received.end() ? 0 : it->second;
    if (got != n)
      return "rank " + std::to_string(r) + " announced " + std::to_string(n) + " payloads, " +
             std::to_string(got) + " arrived";
  }
  return "";
}

bool FrameAssembler::ready(const Pending& p) const {
  if (ranks_ <= 0) return false;
  std::size_t in = p.announced.size() + static_cast<std::size_t>(absent_);
  if (in + unwaited_.size() < static_cast<std::size_t>(count_)) return false;  // the common case
  for (int r : unwaited_) in += p.announced.count(r) ? 0 : 1;
  return in >= static_cast<std::size_t>(count_);
}

void FrameAssembler::close_before(std::uint64_t frame) {
  while (!pending_.empty() && pending_.begin()->first < frame)
    close(pending_.begin(), ClosedFrame::Why::Overtaken);
}

void FrameAssembler::close(Iter it, ClosedFrame::Why why) {
  const std::uint64_t frame = it->first;
  if (why != ClosedFrame::Why::Overtaken) {
    close_before(frame);
    it = pending_.find(frame);
  }
  Pending& p = it->second;
  ClosedFrame c;
  c.why = why;
  c.frame.frame = frame;
  c.frame.step = p.step;
  c.frame.ranks = ranks_;
  c.frame.ranks_heard = static_cast<int>(p.announced.size());
  c.frame.complete = false;
  for (int r = first_; r < first_ + count_ && c.missing.size() < ClosedFrame::kNamed; ++r)
    if (!p.announced.count(r)) c.missing.push_back(r);
  c.missing_count = static_cast<std::uint64_t>(count_) - p.announced.size();
  for (const auto& [r, n] : p.received)
    if (!p.announced.count(r)) c.partial.push_back(r);
  c.discard = inconsistent(p);
  if (!c.discard.empty()) {
    ++counters_.inconsistent;
  } else {
    // Only whole parts: a rank that died in the middle of its part would leave half a field.
    for (auto& [kind, list] : p.payloads) {
      list.erase(std::remove_if(list.begin(), list.end(),
                                [&](const Payload& x) { return !p.announced.count(x.rank); }),
                 list.end());
      if (!list.empty()) c.frame.payloads[kind] = std::move(list);
    }
    if (c.frame.ranks_heard == 0) {
      c.discard = "no rank's part of it arrived whole";
      c.empty = true;
    }
  }
  switch (why) {
    case ClosedFrame::Why::NotWaitedFor:
      ++counters_.unwaited;
      break;
    case ClosedFrame::Why::Timeout:
      ++counters_.timed_out;
      break;
    case ClosedFrame::Why::Bound:
      ++counters_.abandoned;
      break;
    case ClosedFrame::Why::Overtaken:
      ++counters_.overtaken;
      break;
  }
  finish(frame);
  closed_.push_back(std::move(c));
}

void FrameAssembler::close_ready() {
  for (auto it = pending_.begin(); it != pending_.end();) {
    const auto next = std::next(it);
    if (ready(it->second)) close(it, ClosedFrame::Why::NotWaitedFor);
    it = next;
  }
}

void FrameAssembler::set_waited(int rank, bool waited) {
  if (waited) {
    unwaited_.erase(rank);
  } else if (unwaited_.insert(rank).second) {
    close_ready();
  }
}

void FrameAssembler::set_absent(int count) {
  const bool more = count > absent_;
  absent_ = std::max(count, 0);
  if (more) close_ready();
}

void FrameAssembler::expire(Clock::time_point now, Clock::duration timeout) {
  has_now_ = true;
  now_ = now;
  for (auto it = pending_.begin(); it != pending_.end();) {
    const auto next = std::next(it);
    Pending& p = it->second;
    if (!p.stamped) {
      p.stamped = true;
      p.opened = now;
    } else if (now - p.opened >= timeout) {
      close(it, ClosedFrame::Why::Timeout);
    }
    it = next;
  }
}

void FrameAssembler::shift(Clock::duration d) {
  for (auto& [f, p] : pending_)
    if (p.stamped) p.opened += d;
}

void FrameAssembler::expect(std::uint64_t frame) {
  if (finished(frame)) return;
  if (ready(open(frame))) close(pending_.find(frame), ClosedFrame::Why::NotWaitedFor);
}

bool FrameAssembler::discard(std::uint64_t frame) {
  if (finished(frame)) return false;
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

void FrameAssembler::saw(int rank, std::uint64_t frame) {
  auto [it, fresh] = newest_.try_emplace(rank, frame);
  if (!fresh) it->second = std::max(it->second, frame);
}

bool FrameAssembler::awaits_rank_behind(std::uint64_t frame, const Pending& p) const {
  for (int r = first_; r < first_ + count_; ++r) {
    if (p.announced.count(r) || unwaited_.count(r)) continue;
    const auto it = newest_.find(r);
    if (it == newest_.end()) {
      if (absent_ == 0) return true;  // a rank that has sent nothing yet (and is waited for)
    } else if (it->second <= frame) {
      return true;  // not past it: its part of this frame (or the rest of it) is still to come
    }
  }
  return false;
}

void FrameAssembler::enforce_bound() {
  // Beyond max_pending the oldest frame is closed with what arrived, unless a rank it waits for has not
  // reached it yet: the server reads the ranks' connections in turn, one message each, so after a stall a
  // rank that dropped frames (one message each) runs ahead of the others in frame numbers, and their
  // whole parts are still on the way. Such frames wait, bounded by the bytes below, the frame timeout and
  // the rank timeout; a rank that is past the frame and still missing lost its part (closed now).
  while (pending_.size() > max_pending_ &&
         !awaits_rank_behind(pending_.begin()->first, pending_.begin()->second))
    close(pending_.begin(), ClosedFrame::Why::Bound);
  // Beyond the byte cap the oldest frames are given up: writing them would hold their bytes longer.
  while (!pending_.empty() && bytes_ > max_bytes_) {
    const std::uint64_t oldest = pending_.begin()->first;
    over_bytes_.push_back(oldest);
    ++counters_.discarded;
    finish(oldest);
  }
}

std::vector<std::uint64_t> FrameAssembler::take_over_bytes() {
  std::vector<std::uint64_t> out;
  out.swap(over_bytes_);
  return out;
}

std::vector<ClosedFrame> FrameAssembler::take_closed() {
  std::vector<ClosedFrame> out;
  out.swap(closed_);
  return out;
}

}  // namespace povstream::server
