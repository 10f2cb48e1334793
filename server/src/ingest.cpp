#include "ingest.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>
#include <limits>

#include "ack.hpp"
#include "decode.hpp"
#include "povstream/server/cluster/comm.hpp"
#include "povstream/wire/cell_mask.hpp"

namespace povstream::server {
namespace {

bool same(const std::string& s, const zmq::message_t& m) {
  return s.size() == m.size() && std::equal(s.begin(), s.end(), m.data<char>());
}

double seconds(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

// A Config said again is the run's own: the same parameter file, domain, cell size and resources.
bool same_config(const wire::Config& c, const RunConfig& run) {
  if (c.parameter_path() != run.parameter_path || c.parameter_text() != run.parameter_text) return false;
  if (c.domain_size() != 3 || !(c.dx() == run.domain.dx)) return false;
  for (int a = 0; a < 3; ++a)
    if (c.domain(a) != run.domain.cells[static_cast<std::size_t>(a)]) return false;
  if (static_cast<std::size_t>(c.resources_size()) != run.resources.size()) return false;
  for (const auto& r : c.resources()) {
    const auto it = run.resources.find(static_cast<int>(r.index()));
    if (it == run.resources.end() || it->second != r.content()) return false;
  }
  return true;
}

}  // namespace

Ingest::Ingest(zmq::socket_t& router, IngestOptions options, Reject reject, Deliver deliver)
    : socket_(router),
      options_(options),
      assembler_(options.max_pending),
      max_pending_(options.max_pending),
      reject_(std::move(reject)),
      deliver_(std::move(deliver)) {
  for (const Kind& k : kinds())
    if (k.make_ingest) kept_[k.id] = k.make_ingest();
}

void Ingest::handle(std::vector<zmq::message_t>& parts) {
  wire::Header h;
  if (const std::string why = decode_header(parts, &h); !why.empty()) return reject_(why);
  handle(h, parts);
}

void Ingest::handle(const wire::Header& h, std::vector<zmq::message_t>& parts) {
  dispatch(h, parts);
  if (assembler_.has_closed()) take_closed();
}

void Ingest::dispatch(const wire::Header& h, std::vector<zmq::message_t>& parts) {
  const std::uint32_t rank = h.rank();
  if (h.has_hello()) return on_hello(h, rank, parts[0]);
  if (!run_known_ || h.run_id() != run_id_)
    return reject_("message from rank " + std::to_string(rank) + " of run " + hex(h.run_id()) +
                   " that has not said hello");
  if (rank >= ranks_)
    return reject_("rank " + std::to_string(rank) + " of a run of " + std::to_string(ranks_));
  if (rank < share_lo_ || rank >= share_lo_ + share_n_) {
    // Sent before the rank followed its redirect (the messages queued before its Hello to the process that
    // takes it): its frames there start after them. Expected, so not a rejection.
    ++misdirected_;
    return;
  }
  const auto it = rank_.find(rank);
  if (it == rank_.end()) return reject_("rank " + std::to_string(rank) + " has not said hello");
  Rank& r = it->second;
  r.heard = true;  // any message: the rank is alive
  if (r.gone) alive(rank, r);
  if (h.has_heartbeat()) return;               // says nothing else
  if (h.has_bye()) return on_bye(h, rank, r);  // also from a refused rank: the run can still end
  if (r.rejected)
    return reject_("rank " + std::to_string(rank) + " runs another configuration (digest " + hex(r.digest) +
                   ", the run's is " + hex(run_ ? run_->digest : 0) + ")");
  if (h.has_config()) return on_config(h, rank);
  if (h.has_payload()) return on_payload(h, rank, parts);
  if (h.has_end_of_frame()) return on_end_of_frame(h, rank, r, parts[0]);
  if (h.has_ack()) return reject_("an Ack from rank " + std::to_string(rank) + " (Acks go to the ranks)");
  reject_("message from rank " + std::to_string(rank) + " without a body");
}

void Ingest::on_hello(const wire::Header& h, std::uint32_t rank, const zmq::message_t& identity) {
  const std::uint32_t size = h.hello().size();
  if (const std::string why = check_hello(h); !why.empty()) return reject_(why);
  if (!run_known_) {
    know_run(h.run_id(), size);
  } else if (h.run_id() != run_id_) {
    return reject_("hello from run " + hex(h.run_id()) + " while serving run " + hex(run_id_) +
                   " (one run per server)");
  } else if (size != ranks_) {
    return reject_("rank " + std::to_string(rank) + " says the run has " + std::to_string(size) +
                   " ranks, not " + std::to_string(ranks_));
  }
  if (const int p = share_of(rank); p != options_.process) {
    // A K-process job: another server process takes this rank.
    AckContent a;
    a.redirect = options_.endpoints[static_cast<std::size_t>(p)];
    spdlog::debug("rank {} goes to server process {} ({})", rank, p, a.redirect);
    server::send_ack(socket_, std::string_view(identity.data<char>(), identity.size()), run_id_, rank,
                     options_.instance, a);
    return;
  }
  const bool again = rank_.count(rank) > 0;
  Rank& r = rank_[rank];
  r.identity.assign(identity.data<char>(), identity.size());
  r.digest = h.hello().config_digest();
  r.heard = true;
  if (again)
    // It reconnected (or this server asked for it): its Acks go to the new connection from now on; what it
    // had sent on the old one and did not arrive is missing from its frames, which close without it.
    spdlog::info("rank {} said hello again{} ({} pid {}, next frame {}): answering on its new connection",
                 rank, h.hello().resent() ? " (resent)" : "", h.hello().host(), h.hello().pid(),
                 h.hello().next_frame());
  else
    spdlog::debug("hello from rank {} ({} pid {})", rank, h.hello().host(), h.hello().pid());
  if (r.gone) alive(rank, r);
  if (!again && absent_gone_)
    assembler_.set_absent(static_cast<int>(share_n_ - rank_.size()));  // one fewer rank never heard of
  if (run_ && !r.rejected && r.digest != run_->digest) refuse_rank(rank, r);
  send_ack(rank, r, false);
}

void Ingest::know_run(std::uint64_t run_id, std::uint32_t ranks) {
  run_known_ = true;
  run_id_ = run_id;
  ranks_ = ranks;
  const int k = options_.endpoints.empty() ? 1 : static_cast<int>(options_.endpoints.size());
  share_lo_ = static_cast<std::uint32_t>(cluster::share_begin(options_.process, static_cast<int>(ranks), k));
  share_n_ = static_cast<std::uint32_t>(cluster::share_begin(options_.process + 1, static_cast<int>(ranks), k)) -
             share_lo_;
  assembler_.set_ranks(static_cast<int>(ranks), static_cast<int>(share_lo_), static_cast<int>(share_n_));
  if (k == 1)
    spdlog::info("run {}: {} ranks", hex(run_id_), ranks);
  else
    spdlog::info("run {}: {} ranks, of which server process {} takes {}..{}", hex(run_id_), ranks,
                 options_.process, share_lo_, share_lo_ + share_n_ - 1);
}

int Ingest::share_of(std::uint32_t rank) const {
  if (options_.endpoints.size() <= 1) return 0;
  return cluster::share_of(static_cast<int>(rank), static_cast<int>(ranks_),
                           static_cast<int>(options_.endpoints.size()));
}

void Ingest::adopt_config(const wire::Header& config, std::uint32_t ranks) {
  if (!run_known_) know_run(config.run_id(), ranks);
  if (config.run_id() != run_id_ || !config.has_config()) return;
  on_config(config, 0);
  if (assembler_.has_closed()) take_closed();
}

void Ingest::expect(std::uint64_t frame) {
  assembler_.expect(frame);
  if (assembler_.has_closed()) take_closed();
}

void Ingest::on_config(const wire::Header& h, std::uint32_t rank) {
  if (rank != 0) return reject_("config from rank " + std::to_string(rank) + " (only rank 0 sends it)");
  const auto& c = h.config();
  if (run_) {
    // Rank 0 sends it again after a reconnect: the same configuration changes nothing. The same, not one
    // that only claims the run's digest (the digest is the sender's word).
    if (c.config_digest() == run_->digest && same_config(c, *run_))
      return spdlog::info("rank 0 sent the run's configuration again (digest {}): nothing changes",
                          hex(run_->digest));
    if (c.config_digest() == run_->digest)
      return reject_("rank 0 sent a configuration that claims the digest of run " + hex(run_id_) + "'s (" +
                     hex(run_->digest) + ") but differs from it: ignored (a run has one configuration)");
    return reject_("rank 0 sent another configuration (digest " + hex(c.config_digest()) + ") in run " +
                   hex(run_id_) + ", whose configuration has digest " + hex(run_->digest) +
                   ": ignored (a run has one configuration)");
  }
  if (config_broken_)
    return reject_("rank 0 sent its configuration again (digest " + hex(c.config_digest()) +
                   "): the run's first one was unusable, its frames are still discarded");
  if (const std::string why = check_config(c); !why.empty()) return reject_(why);
  std::map<int, std::string> res;
  for (const auto& r : c.resources()) res[static_cast<int>(r.index())] = r.content();
  try {
    run_ = make_run_config(run_id_, c.config_digest(), c.parameter_path(), c.parameter_text(),
                           {c.domain(0), c.domain(1), c.domain(2)}, c.dx(), std::move(res));
    if (const std::string why = check_run(*run_); !why.empty()) {
      run_.reset();
      throw std::invalid_argument(why);
    }
  } catch (const std::exception& e) {
    config_broken_ = true;
    reject_(std::string("config from rank 0: ") + e.what());
    spdlog::error("the run's configuration is unusable, its frames are discarded: {}", e.what());
    for (auto& [n, r] : rank_)
      if (r.bye_ack_due) {
        r.bye_ack_due = false;
        send_ack(n, r, true);
      }
    return;
  }
  std::string items;
  for (const Kind& k : kinds())
    if (k.configured) items += std::to_string(k.configured(*run_)) + " " + k.name + "(s), ";
  spdlog::info("configuration {}: {}{} camera(s), {} resource(s), layout {}", c.parameter_path(), items,
               run_->povray.cameras.size(), run_->povray.resources.size(),
               run_->povray.layout == config::Layout::Seamless ? "seamless" : "patches");
  // Ranks that said hello before the configuration came: the same digest, or their frames are refused.
  for (auto& [n, r] : rank_)
    if (!r.rejected && r.digest != run_->digest) refuse_rank(n, r);
  for (auto& [n, r] : rank_)
    if (r.bye_ack_due) {
      r.bye_ack_due = false;
      send_ack(n, r, true);
    }
  if (on_configured_) on_configured_(h, run_);
  std::vector<CompleteFrame> ready;
  ready.swap(waiting_);
  for (auto& f : ready) deliver(std::move(f));
}

void Ingest::refuse_rank(std::uint32_t rank, Rank& r) {
  r.rejected = true;
  r.frames_received = r.last_frame = 0;  // what it sent before the Config came is not delivered either
  spdlog::error(
      "rank {} runs another configuration (digest {:016x}, the run's Config says {:016x}): its frames are "
      "refused, and the run's frames are written without it, marked incomplete",
      rank, r.digest, run_->digest);
  for (std::uint64_t f : assembler_.frames_of(static_cast<int>(rank)))
    if (assembler_.discard(f))
      discarded(f, 0, "it holds data of rank " + std::to_string(rank) + ", which runs another configuration");
  // Its parts can never count: frames do not wait for them (they close without it, incomplete).
  assembler_.set_waited(static_cast<int>(rank), false);
}

void Ingest::on_payload(const wire::Header& h, std::uint32_t rank, std::vector<zmq::message_t>& parts) {
  const auto& w = h.payload();
  if (parts.size() != 3)
    return reject_("payload of frame " + std::to_string(w.frame()) + " from rank " + std::to_string(rank) +
                   " with " + std::to_string(parts.size() - 2) + " bulk parts, expected 1");
  Payload p;
  p.rank = static_cast<int>(rank);
  const std::string why = check_payload(w, parts[2], &p);
  if (!why.empty())
    return reject_("payload of frame " + std::to_string(w.frame()) + " from rank " + std::to_string(rank) +
                   ": " + why);
  if (run_) {
    if (const std::string bad = check_placement(*run_, p); !bad.empty()) {
      if (assembler_.discard(w.frame())) discarded(w.frame(), 0, "rank " + std::to_string(rank) + ": " + bad);
      return;
    }
  }
  if (const auto kept = kept_.find(p.kind); kept != kept_.end()) {
    if (const std::string why = kept->second->take(w, std::move(parts[2]), p); !why.empty()) {
      if (assembler_.discard(w.frame())) discarded(w.frame(), 0, why);
      return;
    }
    assembler_.add_payload(w.frame(), std::move(p));
    return;
  }
  p.bulk = std::make_shared<zmq::message_t>(std::move(parts[2]));
  assembler_.add_payload(w.frame(), std::move(p));
}

void Ingest::on_end_of_frame(const wire::Header& h, std::uint32_t rank, Rank& r,
                             const zmq::message_t& identity) {
  const auto& e = h.end_of_frame();
  // Compared with the run's digest, or before rank 0's Config came with the rank's Hello (which is
  // compared with the Config when it comes).
  const std::uint64_t digest = run_ ? run_->digest : r.digest;
  if (e.config_digest() != digest) {
    if (assembler_.discard(e.frame()))
      discarded(e.frame(), e.step(),
                "rank " + std::to_string(rank) + "'s end of frame carries configuration digest " +
                    hex(e.config_digest()) + ", the run's is " + hex(digest));
    return;
  }
  std::string why;
  bool whole = false;
  auto done = assembler_.end_of_frame(static_cast<int>(rank), e.frame(), e.step(), e.messages(), e.dropped(),
                                      &why, &whole);
  if (!why.empty()) discarded(e.frame(), e.step(), why);
  if (whole) {
    // Delivered: the rank's part of the frame arrived whole. Reported in its next Ack.
    r.last_frame = r.frames_received == 0 ? e.frame() : std::max(r.last_frame, e.frame());
    ++r.frames_received;
    if (!r.dirty) {
      r.dirty = true;
      dirty_.push_back(rank);
    }
    if (!same(r.identity, identity))
      r.identity.assign(identity.data<char>(), identity.size());  // reconnected
  }
  if (assembler_.has_closed()) take_closed();  // older frames first
  if (done) deliver(std::move(*done));
}

void Ingest::on_bye(const wire::Header& h, std::uint32_t rank, Rank& r) {
  if (!r.bye) ++byes_;
  r.bye = true;
  assembler_.set_waited(static_cast<int>(rank), false);  // it sent all it will send
  const auto& b = h.bye();
  spdlog::info("rank {} closed: {} frames produced, {} sent, {} dropped", rank, b.frames_produced(),
               b.frames_sent(), b.frames_dropped());
  // Before rank 0's Config its digest cannot be checked: the final count waits for it (rank 0's Config
  // precedes rank 0's Bye, so it comes before the run is over).
  if (!run_ && !config_broken_)
    r.bye_ack_due = true;
  else
    send_ack(rank, r, true);
}

void Ingest::deliver(CompleteFrame f) {
  if (config_broken_) return;
  if (!run_) {
    // Bounded like the assembler (frames and bytes): rank 0's configuration may arrive after other
    // ranks' first frames.
    std::uint64_t bytes = f.bytes();
    for (const auto& w : waiting_) bytes += w.bytes();
    while (!waiting_.empty() && (waiting_.size() >= max_pending_ || bytes > kMaxPendingBytes)) {
      spdlog::warn("frame {} given up: no configuration from rank 0 after {} complete frames ({} bytes)",
                   waiting_.front().frame, waiting_.size(), bytes);
      bytes -= waiting_.front().bytes();
      if (on_discarded_) on_discarded_(waiting_.front().frame, waiting_.front().step, false);
      waiting_.erase(waiting_.begin());
      ++discarded_;
    }
    waiting_.push_back(std::move(f));
    return;
  }
  // Every frame passes here, so none holds data of a refused rank, whatever order the ranks were refused
  // in: refusing one rank can close a frame that another rank, refused right after, has data in.
  if (const std::string why = refused_data(f); !why.empty()) return discarded(f.frame, f.step, why);
  // Payloads that came before the configuration were not checked against it yet.
  if (const std::string bad = check_placements(*run_, f); !bad.empty())
    return discarded(f.frame, f.step, bad);
  deliver_(run_, std::move(f));
}

std::string Ingest::refused_data(const CompleteFrame& f) const {
  for (const auto& [kind, list] : f.payloads)
    for (const auto& p : list) {
      const auto it = rank_.find(static_cast<std::uint32_t>(p.rank));
      if (it != rank_.end() && it->second.rejected)
        return "it holds data of rank " + std::to_string(p.rank) + ", which runs another configuration";
    }
  return "";
}

void Ingest::discarded(std::uint64_t frame, std::int64_t step, const std::string& why, bool empty) {
  if (on_discarded_) on_discarded_(frame, step, empty);
  if (empty && options_.endpoints.size() > 1) return;  // the frame may still be written: not counted here
  ++discarded_;
  spdlog::warn("frame {} (step {}) discarded: {}", frame, step, why);
}

void Ingest::take_closed() {
  for (auto f : assembler_.take_over_bytes()) {
    ++discarded_;
    if (on_discarded_) on_discarded_(f, 0, false);
    spdlog::warn("frame {} given up: the frames pending held more than {} bytes", f, kMaxPendingBytes);
  }
  for (auto& c : assembler_.take_closed()) {
    CompleteFrame& f = c.frame;
    std::string missing;
    std::size_t named = 0;
    for (int m : c.missing) {
      const auto it = rank_.find(static_cast<std::uint32_t>(m));
      const char* state = it == rank_.end()     ? "never said hello"
                          : it->second.rejected ? "refused"
                          : it->second.bye      ? "closed"
                          : it->second.gone     ? "silent"
                          : std::find(c.partial.begin(), c.partial.end(), m) != c.partial.end()
                              ? "part of it only"
                              : "nothing of it";
      missing += (missing.empty() ? "" : ", ") + std::to_string(m) + " (" + state + ")";
      ++named;
    }
    if (c.missing_count > named) missing += " and " + std::to_string(c.missing_count - named) + " more";
    std::string why;
    switch (c.why) {
      case ClosedFrame::Why::NotWaitedFor:
        why = "the ranks missing are not waited for";
        break;
      case ClosedFrame::Why::Timeout:
        why = fmt::format("not complete {:.3g} s after its first message", seconds(options_.frame_timeout));
        break;
      case ClosedFrame::Why::Bound:
        why = std::to_string(max_pending_) + " newer frames are pending";
        break;
      case ClosedFrame::Why::Overtaken:
        why = "a later frame closed, so the parts missing here cannot come any more";
        break;
    }
    const std::string heard =
        fmt::format("{} of {} ranks, missing rank(s) {}", f.ranks_heard, f.ranks, missing);
    if (!c.discard.empty()) {
      discarded(f.frame, f.step, why + ": " + c.discard + " (" + heard + ")", c.empty);
      continue;
    }
    if (!options_.write_incomplete) {
      discarded(f.frame, f.step, "incomplete (" + why + "), " + heard + "; not written (--incomplete skip)");
      continue;
    }
    ++incomplete_;
    spdlog::warn("frame {} (step {}) incomplete ({}): {}; written, marked incomplete", f.frame, f.step, why,
                 heard);
    deliver(std::move(f));
  }
}

void Ingest::alive(std::uint32_t rank, Rank& r) {
  r.gone = false;
  --gone_;
  spdlog::info("rank {} sends again, {:.1f} s after its last message: frames wait for it again", rank,
               seconds(last_tick_ - r.last_heard));
  if (!r.bye && !r.rejected) assembler_.set_waited(static_cast<int>(rank), true);
}

void Ingest::check_ranks(std::chrono::steady_clock::time_point now) {
  if (!run_known_) return;
  if (!run_stamped_) {
    run_stamped_ = true;
    run_started_ = now;
  }
  std::vector<std::uint32_t> quiet;
  std::size_t live = 0;
  for (auto& [n, r] : rank_) {
    if (r.heard) {
      r.heard = false;
      r.last_heard = now;
    }
    if (r.gone || r.bye) continue;
    if (now - r.last_heard >= options_.rank_timeout)
      quiet.push_back(n);
    else
      ++live;
  }
  const std::size_t absent = share_n_ - rank_.size();
  const bool absent_due = absent > 0 && !absent_gone_ && now - run_started_ >= options_.rank_timeout;
  if (all_silent_ && live > 0) {
    // A rank speaks again after every rank was quiet: the others are given their rank_timeout from now
    // (they are likely coming back too), not marked gone at once.
    all_silent_ = false;
    for (std::uint32_t n : quiet) rank_[n].last_heard = now;
    quiet.clear();
  }
  if (quiet.empty() && !absent_due) return;
  if (live == 0 && byes_ == 0) {
    // Every rank quiet at once: the solver is paused (a long step, a debugger) or cut off from this server,
    // not a dead rank; waiting for nobody would close every frame. Frames wait, at most frame_timeout.
    if (!all_silent_)
      spdlog::warn(
          "every rank of run {} silent for {:.1f} s or more: frames still wait for them (at most {:.3g} s)",
          hex(run_id_), seconds(options_.rank_timeout), seconds(options_.frame_timeout));
    all_silent_ = true;
    return;
  }
  all_silent_ = false;
  for (std::uint32_t n : quiet) {
    Rank& r = rank_[n];
    r.gone = true;
    ++gone_;
    spdlog::warn("rank {} silent for {:.1f} s: frames no longer wait for it", n, seconds(now - r.last_heard));
    assembler_.set_waited(static_cast<int>(n), false);
  }
  if (absent_due) {
    absent_gone_ = true;
    spdlog::warn("{} rank(s) of run {} never said hello within {:.1f} s: frames no longer wait for them",
                 absent, hex(run_id_), seconds(options_.rank_timeout));
    assembler_.set_absent(static_cast<int>(absent));
  }
}

bool Ingest::run_over() const {
  // Every rank said Bye or is gone (silent, or never said hello): nothing more can come for its frames.
  const std::size_t absent = absent_gone_ ? share_n_ - rank_.size() : 0;
  return run_known_ && byes_ > 0 && byes_ + gone_ + absent >= share_n_;
}

void Ingest::tick(std::chrono::steady_clock::time_point now) {
  if (ticked_ && now - last_tick_ > kStallGap) {
    // Ingest did not read for this long (the writers pushed back): the ranks' messages wait in the socket,
    // so the gap counts against no rank and no frame.
    const auto d = now - last_tick_;
    for (auto& [n, r] : rank_) r.last_heard += d;
    run_started_ += d;
    assembler_.shift(d);
    spdlog::debug("ingest did not read for {:.1f} s: timeouts extended by that", seconds(d));
  }
  ticked_ = true;
  last_tick_ = now;
  if (now >= next_check_) {
    next_check_ = now + kCheckInterval;
    check_ranks(now);
    assembler_.expire(now, options_.frame_timeout);
    if (assembler_.has_closed()) take_closed();
  }
  // Scanned at most every 25 ms: an Ack is at most that late, and a busy ingest does not pay per batch.
  if (dirty_.empty() || now < next_scan_) return;
  next_scan_ = now + std::chrono::milliseconds(25);
  std::size_t keep = 0;
  for (std::uint32_t n : dirty_) {
    Rank& r = rank_[n];
    if (!r.dirty) continue;  // acknowledged since (its Bye)
    if (now - r.last_ack >= kAckInterval)
      send_ack(n, r, false);
    else
      dirty_[keep++] = n;
  }
  dirty_.resize(keep);
}

void Ingest::send_ack(std::uint32_t rank, Rank& r, bool bye) {
  r.dirty = false;
  r.last_ack = std::chrono::steady_clock::now();
  AckContent a;
  a.frames_received = r.frames_received;
  a.last_frame = r.last_frame;
  a.bye = bye;
  server::send_ack(socket_, r.identity, run_id_, rank, options_.instance, a);
}

}  // namespace povstream::server
