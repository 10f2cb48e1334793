#include "povstream/server/server.hpp"

#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <utility>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include <unistd.h>

#include "ack.hpp"
#include "cluster/job.hpp"
#include "decode.hpp"
#include "povstream/server/manifest.hpp"
#include "povstream/server/run.hpp"
#include "povstream/server/security.hpp"
#include "resend_throttle.hpp"
#include "router.hpp"
#include "run_dir.hpp"
#include "run_session.hpp"
#include "serve_tally.hpp"
#include "session_threads.hpp"

namespace povstream::server {
namespace fs = std::filesystem;
namespace {

// Random per server process: the ranks tell a restarted or replacing server from the one before.
std::uint64_t new_instance() {
  std::random_device rd;
  return (std::uint64_t(rd()) << 32) ^ rd() ^
         std::uint64_t(std::chrono::steady_clock::now().time_since_epoch().count());
}

// The endpoint the ranks dial: the bound one, with a wildcard address (tcp://0.0.0.0, tcp://*) replaced by
// this node's name.
std::string advertised(const std::string& bound) {
  for (const std::string wild : {"tcp://0.0.0.0:", "tcp://*:", "tcp://[::]:"})
    if (bound.rfind(wild, 0) == 0) {
      char host[256] = {0};
      if (::gethostname(host, sizeof host - 1) != 0) return bound;
      return "tcp://" + std::string(host) + ":" + bound.substr(wild.size());
    }
  return bound;
}

}  // namespace

// The composition: the socket and its loop here; where a message goes (Router), how often an unknown
// run's rank is asked to say hello again (ResendThrottle), the runs being closed (SessionThreads), the
// directories in use (RunDirsInUse) and the counts and summary (ServeTally) in their own classes.
class Server::Impl {
 public:
  explicit Impl(ServeOptions o)
      : o_(std::move(o)), socket_(ctx_, zmq::socket_type::router), dirs_(o_.out), runs_(o_.max_runs) {
    o_.ingest.instance = new_instance();
    socket_.set(zmq::sockopt::rcvhwm, 10000);
    socket_.set(zmq::sockopt::maxmsgsize, kMaxMessageBytes);  // a larger part disconnects its peer
    // Long enough for the Acks of the last Byes to leave at shutdown; bounded, so a gone peer cannot hold
    // the server.
    socket_.set(zmq::sockopt::linger, 1000);
    curve_ = secure(ctx_, socket_, o_.curve);  // before bind: no handshake without the allow-list
    socket_.bind(o_.listen);
    if (o_.job) {
      // Every process's endpoint: process 0 tells each rank which one takes it.
      o_.ingest.process = o_.job->process();
      o_.ingest.endpoints = o_.job->exchange_endpoints(advertised(bound()));
      if (o_.job->leader())
        for (std::size_t p = 0; p < o_.ingest.endpoints.size(); ++p)
          spdlog::info("server process {} of {}: {}", p, o_.ingest.endpoints.size(), o_.ingest.endpoints[p]);
    }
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

  std::string bound() { return socket_.get(zmq::sockopt::last_endpoint); }

  int run(const std::atomic<bool>& stop) {
    spdlog::info("listening on {}, writing to {}, render {}", bound(), o_.out,
                 backend_name(o_.render_queue.backend));
    bool first_over = false;
    cluster::Job* job = o_.job;
    const bool follower = job && !job->leader();
    bool asked = false, job_stopped = false;
    while (!job_stopped) {
      if (follower) {
        // A process other than 0 stops when process 0 stops the job; a signal here asks process 0 to.
        if (stop.load() && !asked) {
          asked = true;
          job->request_stop();
        }
      } else if (stop.load() || (job && job->stop_requested())) {
        break;
      }
      if (wait_input(std::chrono::milliseconds(job ? 10 : 100))) receive(256);
      if (job) job_stopped = job_events();
      const auto now = std::chrono::steady_clock::now();
      runs_.for_each([now](RunSession& s) { s.send_due_acks(now); });
      first_over = end_sessions();
      if (o_.exit_after_run && first_over) break;
      reap(false);
    }
    const bool interrupted = stop.load() || job_stopped || (job && job->stop_requested());
    if (interrupted && !follower) {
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
      runs_.for_each([now](RunSession& s) { s.send_due_acks(now); });
    }
    if (job && !follower) job->stop();  // the others stop too, after the frames decided so far
    runs_.for_each([this](RunSession& s) {
      const std::size_t n = s.not_written();
      tally_.not_written(n);
      if (n > 0)
        spdlog::warn(
            "run {}: {} frame(s) not written at shutdown (incomplete, or rank 0's configuration never "
            "arrived)",
            hex(s.run_id()), n);
    });
    stop_sessions(interrupted);
    if (root_preview_) root_preview_->close();
    // An idle server leaves an empty manifest in a fresh directory (each commit writes it otherwise).
    if (o_.write && !follower && !fs::exists(fs::path(o_.out) / "manifest.tsv")) Manifest(o_.out).write();
    tally_.log_summary(counters(), {interrupted, curve_ != nullptr, o_.out, o_.preview.dir});
    return 0;
  }

  ServeCounters counters() const {
    std::lock_guard<std::mutex> lock(mutex_);
    ServeCounters c = tally_.counters();
    runs_.for_each([&c](const RunSession& s) { add_to(c, s.counters()); });
    closing_.for_each([&c](const RunSession& s) { add_to(c, s.counters()); });
    c.runs_live = runs_.size();
    if (curve_) c.connections_refused = curve_->counts().refused;
    return c;
  }

 private:
  static constexpr std::chrono::seconds kDrainFor{2};  // reading after a stop request, at most

  // False on timeout and on a signal (EINTR): the caller looks at its stop flag either way.
  bool wait_input(std::chrono::milliseconds timeout) {
    zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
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
        if (!zmq::recv_multipart(socket_, std::back_inserter(parts), zmq::recv_flags::dontwait)) break;
      } catch (const zmq::error_t& e) {
        if (e.num() != EINTR) throw;
        break;
      }
      handle(parts);
    }
    return n;
  }

  void reject(const std::string& why) { tally_.reject(why); }

  void handle(std::vector<zmq::message_t>& parts) {
    std::uint64_t bytes = 0;
    for (std::size_t i = 1; i < parts.size(); ++i) bytes += parts[i].size();  // not the routing id
    tally_.message(bytes);
    wire::Header h;
    if (const std::string why = decode_header(parts, &h); !why.empty()) return reject(why);
    const std::uint64_t id = h.run_id();
    if (RunSession* s = runs_.find(id)) return s->handle(h, parts);
    const std::string who = "rank " + std::to_string(h.rank()) + " of run " + hex(id);
    if (runs_.finished(id))
      return reject("message from " + who + ", which has finished (every rank said goodbye)");
    if (!h.has_hello()) {
      // This server does not know the run: it was restarted, or replaces another one. The rank is asked to
      // say hello again (and rank 0 to send its configuration), then the run resumes.
      ask_resend(h, parts[0]);
      return reject("message from " + who + " that has not said hello");
    }
    if (runs_.full())
      return reject("hello from " + who + ": " + std::to_string(runs_.max_runs()) +
                    " runs are being served already, the most at once");
    auto s = std::make_unique<RunSession>(id, session_env());
    s->handle(h, parts);
    if (s->last_rejected()) return;  // a refused Hello starts no run
    if (runs_.size() > 0) spdlog::info("run {} is new: {} runs being served now", hex(id), runs_.size() + 1);
    std::lock_guard<std::mutex> lock(mutex_);
    tally_.run_started();
    runs_.add(std::move(s));
  }

  // A K-process job's word to the ingest thread: a run (its configuration and directory, on processes other
  // than 0), a frame to expect, the job's end. Returns whether the job stops.
  bool job_events() {
    bool stopping = false;
    for (const cluster::JobEvent& e : o_.job->take_events()) {
      using T = cluster::JobEvent::Type;
      if (e.type == T::Stop) {
        stopping = true;
        continue;
      }
      if (e.type == T::RunDone) continue;  // the run's session sees it in over()
      RunSession* s = runs_.find(e.run_id);
      if (!s && e.type == T::RunStart && !runs_.finished(e.run_id)) {
        // None of this process's ranks has said hello yet (or none ever will): the run's part here still
        // takes part in every frame.
        auto fresh = std::make_unique<RunSession>(e.run_id, session_env());
        s = fresh.get();
        std::lock_guard<std::mutex> lock(mutex_);
        tally_.run_started();
        runs_.add(std::move(fresh));
      }
      if (s) s->on_job_event(e);
    }
    return stopping;
  }

  // Ack{resend} on the sender's connection (ResendThrottle: at most once a second per connection).
  void ask_resend(const wire::Header& from, const zmq::message_t& identity) {
    const std::string_view connection(identity.data<char>(), identity.size());
    if (!resend_.allow(connection, std::chrono::steady_clock::now())) return;
    AckContent a;
    a.resend = true;
    if (!send_ack(socket_, connection, from.run_id(), from.rank(), o_.ingest.instance, a)) return;
    if (tally_.resend_requested() <= ServeTally::kRejectsLogged)
      spdlog::info("run {} is not known here (the server was restarted?): asked rank {} to say hello again",
                   hex(from.run_id()), from.rank());
  }

  RunSessionEnv session_env() {
    RunSessionEnv e;
    e.router = &socket_;
    e.options = &o_;
    e.reject = [this](const std::string& why) { reject(why); };
    e.claim_dir = [this](std::uint64_t id, const RunConfig& run) {
      const RunDir d = dirs_.claim(id, run.povray.filename);
      if (d.resume) tally_.run_resumed();
      return d;
    };
    e.take_root_preview = [this] { return std::move(root_preview_); };
    e.job = o_.job;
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
    std::vector<std::pair<std::uint64_t, bool>> ending;  // run id, over (else silent); in run id order
    runs_.for_each([&](const RunSession& s) {
      // A K-process job's processes other than 0 close a run only when process 0 says it is done.
      const bool follower = o_.job && !o_.job->leader();
      const bool over = s.over(), silent = !over && !follower && now - s.last_message() > idle;
      if (over || silent) ending.emplace_back(s.run_id(), over);
    });
    for (const auto& [id, over] : ending) {
      if (o_.exit_after_run && id == runs_.first_run() && over) return true;
      if (over)
        spdlog::info("run {} is over (every rank said goodbye): writing its last frames{}", hex(id),
                     o_.render_queue.backend != RenderBackend::None ? " and rendering them" : "");
      else
        spdlog::warn(
            "run {}: no message for {} s: writing its last frames and closing it (it resumes if its "
            "ranks come back)",
            hex(id), o_.run_idle_s);
      // A K-process job: process 0 ends the run for every process (silent: before its ranks said Bye).
      if (o_.job && o_.job->leader() && !over) o_.job->end_run(id);
      std::lock_guard<std::mutex> lock(mutex_);
      closing_.start(runs_.remove(id, over));
    }
    return false;
  }

  // Removes the closed sessions (all: waits for every one to close), keeping their counts.
  void reap(bool all) {
    closing_.join_closed(all);
    std::vector<std::unique_ptr<RunSession>> closed;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      closed = closing_.take_joined();
      for (const auto& s : closed) tally_.add(s->counters());
    }
    for (const auto& s : closed) {
      const RunSessionCounters c = s->counters();
      dirs_.release(s->dir());
      spdlog::info(
          "run {} done: {} frames written to {}, {} discarded{}", hex(s->run_id()), c.frames_written,
          s->dir().empty() ? "(none)" : s->dir(), c.frames_discarded,
          c.frames_repeated ? fmt::format(", {} already there not written again", c.frames_repeated) : "");
    }
  }

  template <typename F>
  void for_all(F f) {
    runs_.for_each(f);
    closing_.for_each(f);
  }

  // Closes every session (the live ones in parallel: each flushes its own writers), then removes them.
  void stop_sessions(bool interrupted) {
    if (interrupted) for_all([](RunSession& s) { s.cancel_renders(); });
    std::vector<std::thread> closing;
    runs_.for_each([&closing, interrupted](RunSession& s) {
      closing.emplace_back([&s, interrupted] { s.close(interrupted); });
    });
    for (auto& t : closing) t.join();
    reap(true);
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& s : runs_.remove_all()) tally_.add(s->counters());
  }

  ServeOptions o_;  // o_.ingest.instance: this process's, random
  zmq::context_t ctx_{1};
  zmq::socket_t socket_;
  std::unique_ptr<CurveGuard> curve_;          // the ZAP handler while socket_ is open (security.hpp)
  std::unique_ptr<PreviewLane> root_preview_;  // until the first run writing to --out takes it

  // Ingest thread only.
  RunDirsInUse dirs_;
  ResendThrottle resend_;

  ServeTally tally_;  // any thread
  // counters() reads runs_ and closing_ under it; the ingest thread changes them under it, and moves a
  // session's counts into tally_ in the same step, so a run is never missing from a count or in it twice.
  mutable std::mutex mutex_;
  Router runs_;
  SessionThreads closing_;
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
