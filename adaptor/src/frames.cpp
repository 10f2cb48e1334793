#include "frames.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "log.hpp"
#include "wire.hpp"

namespace povstream::adaptor {

namespace {
std::string format_mb(double mb) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", mb);
  return buf;
}
}  // namespace

Frames::Frames(const config::PovrayConfig& cfg, Sender& sender, const Delivery& delivery,
               std::uint64_t run_id, int rank, std::uint64_t config_digest)
    : cfg_(cfg),
      sender_(sender),
      delivery_(delivery),
      rank_(rank),
      digest_(config_digest),
      bye_template_(make_header(run_id, rank)),
      payload_header_(make_header(run_id, rank)),
      end_header_(make_header(run_id, rank)) {
  end_header_.mutable_end_of_frame()->set_config_digest(digest_);
}

AdaptorError Frames::error(const std::string& what) const {
  return AdaptorError(tag(rank_) + " " + what);
}

bool Frames::begin(std::int64_t step) {
  if (open_)
    throw error("begin_frame(" + std::to_string(step) + ") while frame " + std::to_string(frame_) +
                " is open: call end_frame first");
  if (step % cfg_.spacing != 0) return false;
  open_ = true;
  frame_ = next_frame_++;
  step_ = step;
  dropped_ = false;
  waited_ = false;
  messages_ = 0;
  ++stats_.frames_produced;
  return true;
}

Bulk Frames::reserve(std::size_t bytes) {
  if (dropped_) return Bulk();
  if (sender_.reserve(bytes, std::chrono::milliseconds(0))) return sender_.allocate(bytes);
  // Policy block: the frame as a whole waits at most block_timeout, however many payloads it has.
  std::chrono::milliseconds wait(0);
  if (cfg_.queue_policy == config::QueuePolicy::Block) {
    const auto now = std::chrono::steady_clock::now();
    if (!waited_)
      block_deadline_ = now + std::chrono::milliseconds(static_cast<long long>(cfg_.block_timeout_s * 1000));
    waited_ = true;
    wait = std::chrono::duration_cast<std::chrono::milliseconds>(block_deadline_ - now);
    if (wait.count() > 0 && sender_.reserve(bytes, wait)) return sender_.allocate(bytes);
  }
  const std::string waited =
      wait.count() > 0 ? " after waiting block_timeout " + format_mb(cfg_.block_timeout_s) + " s" : "";
  drop(bytes > sender_.max_in_flight()
           ? "a payload of " + std::to_string(bytes) + " bytes is larger than the whole queue (queue_mb " +
                 format_mb(cfg_.queue_mb) + "): raise queue_mb"
           : "queue full" + waited + ": " + std::to_string(sender_.in_flight()) + " bytes in flight, " +
                 std::to_string(bytes) + " more do not fit under queue_mb " + format_mb(cfg_.queue_mb) +
                 (sender_.peer_alive() ? "" : " (the server is gone)"));
  return Bulk();
}

void Frames::send(const PayloadSpec& spec, Bulk values) {
  auto* p = payload_header_.mutable_payload();
  p->set_frame(frame_);
  p->set_kind(spec.kind);
  p->set_item(spec.item);
  p->set_patch(spec.patch);
  p->set_type(spec.type);
  p->set_components(spec.components);
  p->set_encoding(spec.encoding);
  p->set_sub(spec.sub);
  p->set_digest(spec.mask.digest);
  p->set_unchanged(spec.mask.unchanged);
  if (spec.box) {
    auto* b = p->mutable_box();
    const config::CellBox& c = *spec.box;
    b->set_xlo(c.lo[0]), b->set_ylo(c.lo[1]), b->set_zlo(c.lo[2]);
    b->set_xhi(c.hi[0]), b->set_yhi(c.hi[1]), b->set_zhi(c.hi[2]);
  } else {
    p->set_records(spec.records);
  }
  stats_.bytes_sent += values.size();
  sender_.send(serialize(payload_header_, sender_), std::move(values));
  ++messages_;
}

FrameStatus Frames::end() {
  if (!open_) throw error("end_frame outside a frame: call begin_frame first");
  open_ = false;
  auto* e = end_header_.mutable_end_of_frame();
  e->set_frame(frame_);
  e->set_step(step_);
  e->set_messages(messages_);
  e->set_dropped(dropped_);
  e->set_frames_dropped(stats_.frames_dropped);
  // Tiny and not held to the byte bound: the server must hear about every frame, dropped ones included.
  sender_.send(serialize(end_header_, sender_), Bulk(), /*answered=*/true);
  if (!dropped_) ++stats_.frames_sent;
  report_refused();
  return dropped_ ? FrameStatus::Dropped : FrameStatus::Ok;
}

void Frames::drop(const std::string& why) {
  if (dropped_) return;
  dropped_ = true;
  const std::uint64_t n = ++stats_.frames_dropped;
  // First drop, then every power of two: visible without flooding the solver's log.
  if ((n & (n - 1)) == 0)
    log_warning(rank_, "frame " + std::to_string(frame_) + " (step " + std::to_string(step_) +
                           ") dropped: " + why + "; " + std::to_string(n) + " dropped so far");
}

// ZeroMQ refuses messages at its message high-water mark (no server for a very long time) or when the peer
// broke the connection off (not a povstream server); the frames they belonged to never complete.
void Frames::report_refused() {
  const std::uint64_t n = sender_.refused();
  if (n == refused_reported_) return;
  refused_reported_ = n;
  if ((n & (n - 1)) == 0)
    log_warning(rank_, std::to_string(n) + " messages refused by ZeroMQ (no server reading them)");
}

std::uint64_t Frames::frames_delivered() const {
  // The server counts the frames of this rank that reached it whole (never a dropped one); a frame can
  // only be delivered once sent, which bounds an Ack that is not ours to trust beyond that.
  return std::min(delivery_.frames_received(), stats_.frames_sent);
}

FrameStats Frames::stats() const {
  FrameStats s = stats_;
  s.frame = frame_;
  s.dropped = dropped_ ? 1 : 0;
  s.bytes_in_flight = sender_.in_flight();
  s.frames_delivered = frames_delivered();
  s.server_alive = sender_.peer_alive() ? 1 : 0;
  return s;
}

wire::Header Frames::bye() const {
  wire::Header h = bye_template_;
  auto* b = h.mutable_bye();
  b->set_frames_produced(stats_.frames_produced);
  b->set_frames_sent(stats_.frames_sent);
  b->set_frames_dropped(stats_.frames_dropped);
  return h;
}

}  // namespace povstream::adaptor
