#include "povstream/server/server.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <filesystem>
#include <mutex>
#include <thread>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "ingest.hpp"
#include "povstream/server/frame_pipeline.hpp"
#include "povstream/server/run.hpp"

namespace povstream::server {

class Server::Impl {
 public:
  explicit Impl(ServeOptions o)
      : o_(std::move(o)),
        router_(ctx_, zmq::socket_type::router),
        ingest_(
            router_, o_.max_pending, [this](const std::string& why) { reject(why); },
            [this](std::shared_ptr<const RunConfig> run, CompleteFrame f) {
              pipeline_->enqueue(std::move(run), std::move(f));
            }) {
    router_.set(zmq::sockopt::rcvhwm, 10000);
    // Long enough for the Acks of the last Byes to leave at shutdown; bounded, so a gone peer cannot hold
    // the server.
    router_.set(zmq::sockopt::linger, 1000);
    router_.bind(o_.listen);
    std::filesystem::create_directories(std::filesystem::path(o_.out) / "png");
    if (o_.render == "local") {
      pool_ = std::make_unique<RenderPool>(o_.out, o_.workers, o_.render_settings);
      pool_->on_done([](const RenderJob& j, const std::string& err) {
        if (err.empty())
          spdlog::info("rendered {}", png_path(j.camera, j.frame));
        else
          spdlog::error("render of camera {} frame {} failed: {}", j.camera, j.frame, err);
      });
    }
    PipelineOptions po;
    po.out = o_.out;
    po.writers = o_.writers;
    po.max_frames = o_.writer_queue;
    po.max_bytes = o_.writer_queue_bytes;
    po.write = o_.write;
    pipeline_ = std::make_unique<FramePipeline>(po, pool_.get());
  }

  std::string bound() { return router_.get(zmq::sockopt::last_endpoint); }

  int run(const std::atomic<bool>& stop) {
    spdlog::info("listening on {}, writing to {}, render {}", bound(), o_.out, o_.render);
    while (!stop.load()) {
      zmq::pollitem_t item{router_.handle(), 0, ZMQ_POLLIN, 0};
      zmq::poll(&item, 1, std::chrono::milliseconds(100));
      // Drain what is there before looking at the clock again.
      for (int i = 0; i < 256 && (item.revents & ZMQ_POLLIN); ++i) {
        std::vector<zmq::message_t> parts;
        if (!zmq::recv_multipart(router_, std::back_inserter(parts), zmq::recv_flags::dontwait)) break;
        handle(parts);
      }
      ingest_.send_due_acks(std::chrono::steady_clock::now());
      if (o_.exit_after_run && ingest_.run_over()) break;
    }
    finish_pending();
    pipeline_->close();
    if (pool_) pool_->drain();
    log_summary();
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
    return c;
  }

 private:
  void reject(const std::string& why) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++counters_.rejected;
    // Logged with the reason; the first ones in full, then every 100th, so a flood cannot drown the log.
    if (counters_.rejected <= 10 || counters_.rejected % 100 == 0)
      spdlog::warn("rejected message #{}: {}", counters_.rejected, why);
  }

  void handle(std::vector<zmq::message_t>& parts) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++counters_.messages;
      for (std::size_t i = 1; i < parts.size(); ++i)
        counters_.bytes += parts[i].size();  // not the routing id
    }
    ingest_.handle(parts);
  }

  void finish_pending() {
    if (ingest_.pending() > 0)
      spdlog::warn("{} frame(s) still incomplete at shutdown, not written", ingest_.pending());
  }

  void log_summary() {
    const ServeCounters c = counters();
    spdlog::info(
        "done: {} messages ({:.1f} MB), {} rejected, {} frames written, {} discarded, {} rendered, "
        "{} render failures",
        c.messages, c.bytes / 1e6, c.rejected, c.frames_written, c.frames_discarded, c.renders_ok,
        c.renders_failed);
  }

  ServeOptions o_;
  zmq::context_t ctx_{1};
  zmq::socket_t router_;
  std::unique_ptr<RenderPool> pool_;
  std::unique_ptr<FramePipeline> pipeline_;  // complete frames to files, renders (frame_pipeline.hpp)
  Ingest ingest_;                            // the ingest thread's protocol state (ingest.hpp)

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
