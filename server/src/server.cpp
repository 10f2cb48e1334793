#include "povstream/server/server.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <deque>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <random>
#include <set>
#include <thread>
#include <unordered_map>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "decode.hpp"
#include "povstream/server/manifest.hpp"
#include "povstream/server/run.hpp"
#include "povstream/server/security.hpp"
#include "run_dir.hpp"
#include "run_session.hpp"

namespace povstream::server {
namespace fs = std::filesystem;
namespace {

// Random per server process: the ranks tell a restarted or replacing server from the one before.
std::uint64_t new_instance() {
  std::random_device rd;
  return (std::uint64_t(rd()) << 32) ^ rd() ^
         std::uint64_t(std::chrono::steady_clock::now().time_since_epoch().count());
}

IngestOptions ingest_options(const ServeOptions& o, std::uint64_t instance) {
  IngestOptions i;
  i.max_pending = o.max_pending;
  i.frame_timeout = std::chrono::milliseconds(static_cast<long long>(o.frame_timeout_s * 1000));
  i.rank_timeout = std::chrono::milliseconds(static_cast<long long>(o.rank_timeout_s * 1000));
  i.write_incomplete = o.write_incomplete;
  i.instance = instance;
  return i;
}

void add(ServeCounters& c, const RunSessionCounters& s) {
  c.frames_written += s.frames_written;
  c.frames_discarded += s.frames_discarded;
  c.frames_repeated += s.frames_repeated;
  c.renders_ok += s.renders_ok;
  c.renders_failed += s.renders_failed;
  c.previews_ok += s.previews_ok;
  c.previews_skipped += s.previews_skipped;
  c.previews_failed += s.previews_failed;
}

}  // namespace

class Server::Impl {
 public:
  explicit Impl(ServeOptions o)
      : o_(std::move(o)), instance_(new_instance()), router_(ctx_, zmq::socket_type::router) {
    router_.set(zmq::sockopt::rcvhwm, 10000);
    router_.set(zmq::sockopt::maxmsgsize, kMaxMessageBytes);  // a larger part disconnects its peer
    // Long enough for the Acks of the last Byes to leave at shutdown; bounded, so a gone peer cannot hold
    // the server.
    router_.set(zmq::sockopt::linger, 1000);
    curve_ = secure(ctx_, router_, o_.curve);  // before bind: no handshake without the allow-list
    router_.bind(o_.listen);
    std::filesystem::create_directories(std::filesystem::path(o_.out) / "png");
    if (!o_.preview.dir.empty()) {
      // Made now: a bad --preview is a usage error at startup, and the page is there before the first run.
      root_preview_ = std::make_unique<PreviewLane>(o_.out, o_.preview);
      spdlog::info("preview of each frame in {}/index.html ({}x{}, +Q{}, photons {}; the latest {} kept)",
                   o_.preview.dir, o_.preview.settings.width, o_.preview.settings.height,
                   o_.preview.settings.quality, o_.preview.settings.photons ? "on" : "off", o_.preview.strip);
    }
  }

  ~Impl() { stop_sessions(true); }

  std::string bound() { return router_.get(zmq::sockopt::last_endpoint); }

  int run(const std::atomic<bool>& stop) {
    spdlog::info("listening on {}, writing to {}, render {}", bound(), o_.out, o_.render);
    bool first_over = false;
    while (!stop.load()) {
      if (wait_input(std::chrono::milliseconds(100))) receive(256);
      const auto now = std::chrono::steady_clock::now();
      for (auto& [id, s] : sessions_) s->send_due_acks(now);
      first_over = end_sessions();
      if (o_.exit_after_run && first_over) break;
      reap(false);
    }
    const bool interrupted = stop.load();
    if (interrupted) {
      spdlog::info("stopping: reading what has arrived for at most {} s, then writing the complete frames",
                   kDrainFor.count());
      // The renders go first: stopping povray takes at most its grace period; what is left can be
      // rendered later with `povstream render`.
      for_all([](RunSession& s) { s.cancel_renders(); });
      if (root_preview_) root_preview_->cancel();
      const auto until = std::chrono::steady_clock::now() + kDrainFor;
      // What has arrived includes what ZeroMQ's I/O thread has not moved into the socket yet (it refills
      // the queue as it is read, and reads no further than its high-water mark): the socket is empty only
      // once nothing more comes for a moment.
      while (std::chrono::steady_clock::now() < until)
        if (receive(256) < 256 && !wait_input(std::chrono::milliseconds(20))) break;
      const auto now = std::chrono::steady_clock::now();
      for (auto& [id, s] : sessions_) s->send_due_acks(now);
    }
    for (auto& [id, s] : sessions_) {
      const std::size_t n = s->not_written();
      incomplete_ += n;
      if (n > 0)
        spdlog::warn(
            "run {}: {} frame(s) not written at shutdown (incomplete, or rank 0's configuration never "
            "arrived)",
            hex(id), n);
    }
    stop_sessions(interrupted);
    if (root_preview_) root_preview_->close();
    // An idle server leaves an empty manifest in a fresh directory (each commit writes it otherwise).
    if (o_.write && !fs::exists(fs::path(o_.out) / "manifest.tsv")) Manifest(o_.out).write();
    log_summary(interrupted);
    return 0;
  }

  ServeCounters counters() const {
    std::lock_guard<std::mutex> lock(mutex_);
    ServeCounters c = counters_;
    for (const auto& [id, s] : sessions_) add(c, s->counters());
    for (const auto& f : finishing_) add(c, f->session->counters());
    c.runs_live = sessions_.size();
    if (curve_) c.connections_refused = curve_->counts().refused;
    return c;
  }

 private:
  static constexpr std::chrono::seconds kDrainFor{2};  // reading after a stop request, at most
  static constexpr std::uint64_t kRejectsLogged = 10;  // in full; after them only every 100th
  static constexpr std::size_t kFinishedKept = 4096;   // run ids remembered as finished
  static constexpr std::chrono::seconds kResendEvery{1};

  // A session whose ranks all said Bye: flushed (its frames written, renders done) on a thread of its own,
  // so that the ingest thread goes on serving the other runs.
  struct Finishing {
    std::unique_ptr<RunSession> session;
    std::thread thread;
    std::atomic<bool> done{false};
  };

  // False on timeout and on a signal (EINTR): the caller looks at its stop flag either way.
  bool wait_input(std::chrono::milliseconds timeout) {
    zmq::pollitem_t item{router_.handle(), 0, ZMQ_POLLIN, 0};
    try {
      zmq::poll(&item, 1, timeout);
    } catch (const zmq::error_t& e) {
      if (e.num() != EINTR) throw;
      return false;
    }
    return item.revents & ZMQ_POLLIN;
  }

  // Handles up to `most` messages that are already there; returns how many.
  int receive(int most) {
    int n = 0;
    for (; n < most; ++n) {
      std::vector<zmq::message_t> parts;
      try {
        if (!zmq::recv_multipart(router_, std::back_inserter(parts), zmq::recv_flags::dontwait)) break;
      } catch (const zmq::error_t& e) {
        if (e.num() != EINTR) throw;
        break;
      }
      handle(parts);
    }
    return n;
  }

  void reject(const std::string& why) {
    std::lock_guard<std::mutex> lock(mutex_);
    const std::uint64_t n = ++counters_.rejected;
    // The first ones in full, then every 100th, so a flood cannot drown the log; the summary has the total.
    if (n < kRejectsLogged)
      spdlog::warn("rejected message #{}: {}", n, why);
    else if (n == kRejectsLogged)
      spdlog::warn("rejected message #{}: {} (further rejections suppressed, logged every 100th)", n, why);
    else if (n % 100 == 0)
      spdlog::warn("further rejections suppressed, {} so far; #{}: {}", n, n, why);
  }

  void handle(std::vector<zmq::message_t>& parts) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++counters_.messages;
      for (std::size_t i = 1; i < parts.size(); ++i)
        counters_.bytes += parts[i].size();  // not the routing id
    }
    wire::Header h;
    if (const std::string why = decode_header(parts, &h); !why.empty()) return reject(why);
    const std::uint64_t id = h.run_id();
    if (const auto it = sessions_.find(id); it != sessions_.end()) return it->second->handle(h, parts);
    const std::string who = "rank " + std::to_string(h.rank()) + " of run " + hex(id);
    if (finished_.count(id))
      return reject("message from " + who + ", which has finished (every rank said goodbye)");
    if (!h.has_hello()) {
      // This server does not know the run: it was restarted, or replaces another one. The rank is asked to
      // say hello again (and rank 0 to send its configuration), then the run resumes.
      ask_resend(h, parts[0]);
      return reject("message from " + who + " that has not said hello");
    }
    if (sessions_.size() >= o_.max_runs)
      return reject("hello from " + who + ": " + std::to_string(o_.max_runs) +
                    " runs are being served already, the most at once");
    auto s = std::make_unique<RunSession>(id, session_env());
    s->handle(h, parts);
    if (s->last_rejected()) return;  // a refused Hello starts no run
    if (!sessions_.empty())
      spdlog::info("run {} is new: {} runs being served now", hex(id), sessions_.size() + 1);
    if (!first_run_) first_run_ = id;
    std::lock_guard<std::mutex> lock(mutex_);
    ++counters_.runs;
    sessions_.emplace(id, std::move(s));
  }

  // Ack{resend} on the sender's connection, at most once a second per connection, never waiting.
  void ask_resend(const wire::Header& from, const zmq::message_t& identity) {
    const auto now = std::chrono::steady_clock::now();
    std::string key(identity.data<char>(), identity.size());
    if (const auto it = last_resend_.find(key); it != last_resend_.end() && now - it->second < kResendEvery)
      return;
    if (last_resend_.size() >= 4096)  // bounded: forget the connections not asked within the last second
      for (auto it = last_resend_.begin(); it != last_resend_.end();)
        it = now - it->second >= kResendEvery ? last_resend_.erase(it) : std::next(it);
    if (last_resend_.size() >= 4096) return;
    last_resend_[key] = now;
    wire::Header h;
    h.set_version(wire::VERSION_CURRENT);
    h.set_run_id(from.run_id());
    h.set_rank(from.rank());
    h.mutable_ack()->set_resend(true);
    h.mutable_ack()->set_instance(instance_);
    h.mutable_ack()->set_server("povstream serve");
    const std::string bytes = h.SerializeAsString();
    try {
      zmq::message_t id(identity.data(), identity.size());
      if (!router_.send(id, zmq::send_flags::sndmore | zmq::send_flags::dontwait)) return;
      router_.send(zmq::buffer(bytes), zmq::send_flags::dontwait);
    } catch (const zmq::error_t& e) {
      spdlog::debug("resend request to rank {} not sent: {}", from.rank(), e.what());
      return;
    }
    std::uint64_t n;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      n = ++counters_.resend_requests;
    }
    if (n <= kRejectsLogged)
      spdlog::info("run {} is not known here (the server was restarted?): asked rank {} to say hello again",
                   hex(from.run_id()), from.rank());
  }

  RunSessionEnv session_env() {
    RunSessionEnv e;
    e.router = &router_;
    e.options = &o_;
    e.ingest = ingest_options(o_, instance_);
    e.reject = [this](const std::string& why) { reject(why); };
    e.claim_dir = [this](std::uint64_t id, const RunConfig& run) {
      const RunDir d = choose_run_dir(o_.out, id, run.povray.filename, [this, id](const std::string& p) {
        const auto it = dirs_.find(p);
        return it != dirs_.end() && it->second != id;
      });
      dirs_[d.path] = id;
      if (d.resume) {
        std::lock_guard<std::mutex> lock(mutex_);
        ++counters_.runs_resumed;
      }
      return d;
    };
    e.take_root_preview = [this] { return std::move(root_preview_); };
    return e;
  }

  // Moves the sessions whose ranks all said Bye to their own threads, to be flushed and removed. Returns
  // whether the server's first run is among them (--exit-after-run: then they stay, for run() to close).
  // A run silent for run_idle_s is ended the same way, but not remembered as finished: if its ranks come
  // back they are asked to say hello again and the run resumes in its directory.
  bool end_sessions() {
    const auto now = std::chrono::steady_clock::now();
    const auto idle = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(o_.run_idle_s));
    for (auto it = sessions_.begin(); it != sessions_.end();) {
      RunSession& s = *it->second;
      const bool over = s.over(), silent = !over && now - s.last_message() > idle;
      if (!over && !silent) {
        ++it;
        continue;
      }
      if (o_.exit_after_run && it->first == first_run_ && over) return true;
      if (over) {
        finish(it->first);
        spdlog::info("run {} is over (every rank said goodbye): writing its last frames{}", hex(it->first),
                     o_.render != "none" ? " and rendering them" : "");
      } else {
        spdlog::warn(
            "run {}: no message for {} s: writing its last frames and closing it (it resumes if its "
            "ranks come back)",
            hex(it->first), o_.run_idle_s);
      }
      auto f = std::make_unique<Finishing>();
      f->session = std::move(it->second);
      Finishing* p = f.get();
      {
        std::lock_guard<std::mutex> lock(mutex_);
        it = sessions_.erase(it);
        finishing_.push_back(std::move(f));
      }
      p->thread = std::thread([p] {
        p->session->close(false);
        p->done = true;
      });
    }
    return false;
  }

  void finish(std::uint64_t id) {
    finished_.insert(id);
    finished_order_.push_back(id);
    if (finished_order_.size() > kFinishedKept) {
      finished_.erase(finished_order_.front());
      finished_order_.pop_front();
    }
  }

  // Removes the finished sessions whose flush is done (all: waits for them).
  void reap(bool all) {
    for (auto it = finishing_.begin(); it != finishing_.end();) {
      Finishing& f = **it;
      if (!all && !f.done) {
        ++it;
        continue;
      }
      f.thread.join();
      const RunSessionCounters c = f.session->counters();
      release_dir(f.session->dir());
      spdlog::info(
          "run {} done: {} frames written to {}, {} discarded{}", hex(f.session->run_id()), c.frames_written,
          f.session->dir().empty() ? "(none)" : f.session->dir(), c.frames_discarded,
          c.frames_repeated ? fmt::format(", {} already there not written again", c.frames_repeated) : "");
      std::lock_guard<std::mutex> lock(mutex_);
      add(counters_, c);
      not_rendered_ += c.renders_not_done;
      it = finishing_.erase(it);
    }
  }

  void release_dir(const std::string& d) {
    if (!d.empty()) dirs_.erase(d);
  }

  template <typename F>
  void for_all(F f) {
    for (auto& [id, s] : sessions_) f(*s);
    for (auto& x : finishing_) f(*x->session);
  }

  // Closes every session (the live ones in parallel: each flushes its own writers), then removes them.
  void stop_sessions(bool interrupted) {
    if (interrupted) for_all([](RunSession& s) { s.cancel_renders(); });
    std::vector<std::thread> closing;
    for (auto& [id, s] : sessions_)
      closing.emplace_back([&session = *s, interrupted] { session.close(interrupted); });
    for (auto& t : closing) t.join();
    reap(true);
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& [id, s] : sessions_) {
      const RunSessionCounters c = s->counters();
      add(counters_, c);
      not_rendered_ += c.renders_not_done;
    }
    sessions_.clear();
  }

  void log_summary(bool interrupted) {
    const ServeCounters c = counters();
    spdlog::info(
        "{}: {} messages ({:.1f} MB), {} rejected, {} frames written, {} discarded, {} incomplete, "
        "{} rendered, {} render failures{}{}",
        interrupted ? "stopped" : "done", c.messages, c.bytes / 1e6, c.rejected, c.frames_written,
        c.frames_discarded, incomplete_, c.renders_ok, c.renders_failed,
        curve_ ? fmt::format(", {} connections refused (CURVE)", c.connections_refused) : "",
        not_rendered_
            ? fmt::format(", {} renders not done (povstream render {} does them)", not_rendered_, o_.out)
            : "");
    spdlog::info(
        "{} run(s) served ({} resumed), {} frame(s) already written not written again, {} request(s) to "
        "say hello again",
        c.runs, c.runs_resumed, c.frames_repeated, c.resend_requests);
    if (!o_.preview.dir.empty())
      spdlog::info("previews in {}: {} rendered, {} skipped (newer frames came first), {} failed",
                   o_.preview.dir, c.previews_ok, c.previews_skipped, c.previews_failed);
  }

  ServeOptions o_;
  std::uint64_t instance_;
  zmq::context_t ctx_{1};
  zmq::socket_t router_;
  std::unique_ptr<CurveGuard> curve_;          // the ZAP handler while router_ is open (security.hpp)
  std::unique_ptr<PreviewLane> root_preview_;  // until the first run writing to --out takes it

  // Ingest thread; changes to the two containers are made under mutex_ (counters() reads them).
  std::map<std::uint64_t, std::unique_ptr<RunSession>> sessions_;  // live runs by run id
  std::vector<std::unique_ptr<Finishing>> finishing_;
  std::map<std::string, std::uint64_t> dirs_;  // directories in use by a run (live or finishing)
  std::set<std::uint64_t> finished_;
  std::deque<std::uint64_t> finished_order_;
  std::unordered_map<std::string, std::chrono::steady_clock::time_point> last_resend_;  // by routing id
  std::optional<std::uint64_t> first_run_;

  std::size_t incomplete_ = 0;      // frames not written at shutdown
  std::uint64_t not_rendered_ = 0;  // under mutex_

  mutable std::mutex mutex_;
  ServeCounters counters_;  // messages, rejections, and what finished sessions counted
};

Server::Server(ServeOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}
Server::~Server() = default;
int Server::run(const std::atomic<bool>& stop) {
  return impl_->run(stop);
}
ServeCounters Server::counters() const {
  return impl_->counters();
}
std::string Server::bound_endpoint() const {
  return impl_->bound();
}

}  // namespace povstream::server
