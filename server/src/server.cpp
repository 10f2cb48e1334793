#include "povstream/server/server.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <mutex>
#include <random>
#include <thread>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "decode.hpp"
#include "ingest.hpp"
#include "povstream/server/frame_pipeline.hpp"
#include "povstream/server/manifest.hpp"
#include "povstream/server/run.hpp"

namespace povstream::server {
namespace {

// Random per server process: the ranks tell a restarted or replacing server from the one before.
std::uint64_t new_instance() {
  std::random_device rd;
  return (std::uint64_t(rd()) << 32) ^ rd() ^
         std::uint64_t(std::chrono::steady_clock::now().time_since_epoch().count());
}

IngestOptions ingest_options(const ServeOptions& o) {
  IngestOptions i;
  i.max_pending = o.max_pending;
  i.frame_timeout = std::chrono::milliseconds(static_cast<long long>(o.frame_timeout_s * 1000));
  i.rank_timeout = std::chrono::milliseconds(static_cast<long long>(o.rank_timeout_s * 1000));
  i.write_incomplete = o.write_incomplete;
  i.instance = new_instance();
  return i;
}

}  // namespace

class Server::Impl {
 public:
  explicit Impl(ServeOptions o)
      : o_(std::move(o)),
        router_(ctx_, zmq::socket_type::router),
        ingest_(
            router_, ingest_options(o_), [this](const std::string& why) { reject(why); },
            [this](std::shared_ptr<const RunConfig> run, CompleteFrame f) {
              pipeline_->enqueue(std::move(run), std::move(f));
            }) {
    router_.set(zmq::sockopt::rcvhwm, 10000);
    // Long enough for the Acks of the last Byes to leave at shutdown; bounded, so a gone peer cannot hold
    // the server.
    router_.set(zmq::sockopt::linger, 1000);
    curve_ = secure(ctx_, router_, o_.curve);  // before bind: no handshake without the allow-list
    router_.bind(o_.listen);
    std::filesystem::create_directories(std::filesystem::path(o_.out) / "png");
    if (o_.render != "none") {
      RenderQueueOptions q = o_.render_queue;
      q.backend = parse_backend(o_.render);
      q.workers = o_.workers;
      q.settings = o_.render_settings;
      pool_ = std::make_unique<RenderPool>(o_.out, q);
      pool_->on_done([](const RenderJob& j, const std::string& err) {
        if (err.empty())
          spdlog::info("rendered {}", png_path(j.camera, j.frame));
        else
          spdlog::error("render of camera {} frame {} failed: {} (log: {})", j.camera, j.frame, err,
                        log_path(j.camera, j.frame));
      });
      pool_->on_retry([retries = q.retries](const RenderJob& j, const std::string& err) {
        spdlog::warn("render of camera {} frame {} failed (attempt {} of {}), queued again: {}", j.camera,
                     j.frame, j.attempt, retries + 1, err);
      });
    }
    if (!o_.preview.dir.empty()) {
      preview_ = std::make_unique<PreviewLane>(o_.out, o_.preview);
      spdlog::info("preview of each frame in {}/index.html ({}x{}, +Q{}, photons {}; the latest {} kept)",
                   o_.preview.dir, o_.preview.settings.width, o_.preview.settings.height,
                   o_.preview.settings.quality, o_.preview.settings.photons ? "on" : "off", o_.preview.strip);
    }
    PipelineOptions po;
    if (preview_)
      po.on_commit = [this](const RunConfig& run, const WrittenFrame& w) { offer_preview(run, w); };
    po.out = o_.out;
    po.writers = o_.writers;
    po.max_frames = o_.writer_queue;
    po.max_bytes = o_.writer_queue_bytes;
    po.write = o_.write;
    pipeline_ = std::make_unique<FramePipeline>(po, pool_.get(), o_.stages ? o_.stages() : default_stages());
  }

  std::string bound() { return router_.get(zmq::sockopt::last_endpoint); }

  int run(const std::atomic<bool>& stop) {
    spdlog::info("listening on {}, writing to {}, render {}", bound(), o_.out, o_.render);
    // The writers are stopped on every way out, exceptions included.
    struct ClosePipeline {
      FramePipeline& p;
      ~ClosePipeline() { p.close(); }
    } close_pipeline{*pipeline_};
    while (!stop.load()) {
      if (wait_input(std::chrono::milliseconds(100))) receive(256);
      ingest_.send_due_acks(std::chrono::steady_clock::now());
      if (o_.exit_after_run && ingest_.run_over()) break;
    }
    const bool interrupted = stop.load();
    std::uint64_t not_rendered = 0;
    if (interrupted) {
      spdlog::info("stopping: reading what has arrived for at most {} s, then writing the complete frames",
                   kDrainFor.count());
      // The renders go first: stopping povray takes at most its grace period; what is left can be
      // rendered later with `povstream render`.
      if (pool_) pool_->cancel();
      if (preview_) preview_->cancel();
      const auto until = std::chrono::steady_clock::now() + kDrainFor;
      while (std::chrono::steady_clock::now() < until && receive(256) == 256) {
      }
      ingest_.send_due_acks(std::chrono::steady_clock::now());
    }
    finish_pending();
    pipeline_->close();
    if (preview_) preview_->close();  // the newest frame's preview, if one is waiting
    if (pool_) {
      if (!interrupted) pool_->drain();
      not_rendered = pool_->cancelled();
    }
    // An idle server leaves an empty manifest in a fresh directory (each commit writes it otherwise).
    if (o_.write && !std::filesystem::exists(std::filesystem::path(o_.out) / "manifest.tsv"))
      Manifest(o_.out).write();
    log_summary(interrupted, not_rendered);
    return 0;
  }

  ServeCounters counters() const {
    std::lock_guard<std::mutex> lock(mutex_);
    ServeCounters c = counters_;
    c.frames_written = pipeline_->written();
    c.frames_discarded = ingest_.frames_discarded() + pipeline_->failed();
    if (pool_) {
      c.renders_ok = pool_->rendered();
      c.renders_failed = pool_->failed();
    }
    if (curve_) c.connections_refused = curve_->counts().refused;
    if (preview_) {
      c.previews_ok = preview_->rendered();
      c.previews_skipped = preview_->skipped();
      c.previews_failed = preview_->failed();
    }
    return c;
  }

 private:
  static constexpr std::chrono::seconds kDrainFor{2};  // reading after a stop request, at most
  static constexpr std::uint64_t kRejectsLogged = 10;  // in full; after them only every 100th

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
    ingest_.handle(h, parts);
  }

  // The commit hook: the frame's preview, of the camera asked for (or the run's lowest one).
  void offer_preview(const RunConfig& run, const WrittenFrame& w) {
    const auto& cams = run.povray.cameras;
    if (cams.empty()) return;
    int cam = cams.front().id;
    for (const auto& c : cams) cam = std::min(cam, c.id);
    if (o_.preview.camera >= 0) {
      bool found = false;
      for (const auto& c : cams) found = found || c.id == o_.preview.camera;
      if (found)
        cam = o_.preview.camera;
      else if (!preview_camera_warned_.exchange(true))
        spdlog::warn("preview: the run has no camera {}; previews show camera {}", o_.preview.camera, cam);
    }
    preview_->offer({w.frame, w.step, cam, std::chrono::system_clock::now()});
  }

  void finish_pending() {
    incomplete_ = ingest_.pending() + ingest_.waiting();
    if (ingest_.pending() > 0)
      spdlog::warn("{} frame(s) still incomplete at shutdown, not written", ingest_.pending());
    if (ingest_.waiting() > 0)
      spdlog::warn("{} complete frame(s) not written: rank 0's configuration never arrived",
                   ingest_.waiting());
  }

  void log_summary(bool interrupted, std::uint64_t not_rendered) {
    const ServeCounters c = counters();
    spdlog::info(
        "{}: {} messages ({:.1f} MB), {} rejected, {} frames written, {} discarded, {} incomplete, "
        "{} rendered, {} render failures{}{}",
        interrupted ? "stopped" : "done", c.messages, c.bytes / 1e6, c.rejected, c.frames_written,
        c.frames_discarded, incomplete_, c.renders_ok, c.renders_failed,
        curve_ ? fmt::format(", {} connections refused (CURVE)", c.connections_refused) : "",
        not_rendered
            ? fmt::format(", {} renders not done (povstream render {} does them)", not_rendered, o_.out)
            : "");
    if (preview_)
      spdlog::info("previews in {}: {} rendered, {} skipped (newer frames came first), {} failed",
                   o_.preview.dir, c.previews_ok, c.previews_skipped, c.previews_failed);
  }

  ServeOptions o_;
  zmq::context_t ctx_{1};
  zmq::socket_t router_;
  std::unique_ptr<CurveGuard> curve_;  // the ZAP handler while router_ is open (security.hpp)
  std::unique_ptr<RenderPool> pool_;
  std::unique_ptr<PreviewLane> preview_;  // before pipeline_: the pipeline's writers offer it frames
  std::atomic<bool> preview_camera_warned_{false};
  std::unique_ptr<FramePipeline> pipeline_;  // complete frames to files, renders (frame_pipeline.hpp)
  Ingest ingest_;                            // the ingest thread's protocol state (ingest.hpp)

  std::size_t incomplete_ = 0;  // frames not written at shutdown

  mutable std::mutex mutex_;
  ServeCounters counters_;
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
