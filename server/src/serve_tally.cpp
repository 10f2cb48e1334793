#include "serve_tally.hpp"

#include <spdlog/spdlog.h>

namespace povstream::server {

void add_to(ServeCounters& c, const RunSessionCounters& s) {
  c.frames_written += s.frames_written;
  c.frames_discarded += s.frames_discarded;
  c.frames_repeated += s.frames_repeated;
  c.renders_ok += s.renders_ok;
  c.renders_failed += s.renders_failed;
  c.previews_ok += s.previews_ok;
  c.previews_skipped += s.previews_skipped;
  c.previews_failed += s.previews_failed;
}

void ServeTally::message(std::uint64_t bytes) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++counters_.messages;
  counters_.bytes += bytes;
}

void ServeTally::reject(const std::string& why) {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::uint64_t n = ++counters_.rejected;
  if (n < kRejectsLogged)
    spdlog::warn("rejected message #{}: {}", n, why);
  else if (n == kRejectsLogged)
    spdlog::warn("rejected message #{}: {} (further rejections suppressed, logged every 100th)", n, why);
  else if (n % 100 == 0)
    spdlog::warn("further rejections suppressed, {} so far; #{}: {}", n, n, why);
}

std::uint64_t ServeTally::resend_requested() {
  std::lock_guard<std::mutex> lock(mutex_);
  return ++counters_.resend_requests;
}

void ServeTally::run_started() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++counters_.runs;
}

void ServeTally::run_resumed() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++counters_.runs_resumed;
}

void ServeTally::add(const RunSessionCounters& s) {
  std::lock_guard<std::mutex> lock(mutex_);
  add_to(counters_, s);
  not_rendered_ += s.renders_not_done;
}

void ServeTally::not_written(std::size_t frames) {
  std::lock_guard<std::mutex> lock(mutex_);
  not_written_ += frames;
}

ServeCounters ServeTally::counters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return counters_;
}

void ServeTally::log_summary(const ServeCounters& c, const SummaryContext& ctx) const {
  std::size_t not_written;
  std::uint64_t not_rendered;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    not_written = not_written_;
    not_rendered = not_rendered_;
  }
  spdlog::info(
      "{}: {} messages ({:.1f} MB), {} rejected, {} frames written, {} discarded, {} incomplete, "
      "{} rendered, {} render failures{}{}",
      ctx.interrupted ? "stopped" : "done", c.messages, c.bytes / 1e6, c.rejected, c.frames_written,
      c.frames_discarded, not_written, c.renders_ok, c.renders_failed,
      ctx.curve ? fmt::format(", {} connections refused (CURVE)", c.connections_refused) : "",
      not_rendered
          ? fmt::format(", {} renders not done (povstream render {} does them)", not_rendered, ctx.out)
          : "");
  spdlog::info(
      "{} run(s) served ({} resumed), {} frame(s) already written not written again, {} request(s) to "
      "say hello again",
      c.runs, c.runs_resumed, c.frames_repeated, c.resend_requests);
  if (!ctx.preview_dir.empty())
    spdlog::info("previews in {}: {} rendered, {} skipped (newer frames came first), {} failed",
                 ctx.preview_dir, c.previews_ok, c.previews_skipped, c.previews_failed);
}

}  // namespace povstream::server
