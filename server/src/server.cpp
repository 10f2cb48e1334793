#include "povstream/server/server.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <thread>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "povstream.pb.h"
#include "povstream/config/parameter_file.hpp"
#include "povstream/server/frame_assembler.hpp"
#include "povstream/server/frame_writer.hpp"
#include "povstream/server/manifest.hpp"
#include "povstream/server/run.hpp"

namespace povstream::server {

namespace {

struct WriteItem {
  std::shared_ptr<const RunConfig> run;
  CompleteFrame frame;
};

config::CellBox to_box(const wire::CellBox& b) {
  config::CellBox c;
  c.lo = {b.xlo(), b.ylo(), b.zlo()};
  c.hi = {b.xhi(), b.yhi(), b.zhi()};
  return c;
}

}  // namespace

class Server::Impl {
 public:
  explicit Impl(ServeOptions o)
      : o_(std::move(o)),
        pull_(ctx_, zmq::socket_type::pull),
        assembler_(o_.max_pending),
        writer_(o_.out),
        manifest_(o_.out) {
    pull_.set(zmq::sockopt::rcvhwm, 10000);
    pull_.set(zmq::sockopt::linger, 0);
    pull_.bind(o_.listen);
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
  }

  std::string bound() { return pull_.get(zmq::sockopt::last_endpoint); }

  int run(const std::atomic<bool>& stop) {
    std::thread writer([this] { write_loop(); });
    spdlog::info("listening on {}, writing to {}, render {}", bound(), o_.out, o_.render);
    while (!stop.load()) {
      zmq::pollitem_t item{pull_.handle(), 0, ZMQ_POLLIN, 0};
      zmq::poll(&item, 1, std::chrono::milliseconds(100));
      // Drain what is there before looking at the clock again.
      for (int i = 0; i < 256 && (item.revents & ZMQ_POLLIN); ++i) {
        std::vector<zmq::message_t> parts;
        if (!zmq::recv_multipart(pull_, std::back_inserter(parts), zmq::recv_flags::dontwait)) break;
        handle(parts);
      }
      if (o_.exit_after_run && run_over()) break;
    }
    finish_pending();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      closing_ = true;
    }
    cv_.notify_all();
    writer.join();
    if (pool_) pool_->drain();
    log_summary();
    return 0;
  }

  ServeCounters counters() const {
    std::lock_guard<std::mutex> lock(mutex_);
    ServeCounters c = counters_;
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
      for (const auto& p : parts) counters_.bytes += p.size();
    }
    wire::Header h;
    if (parts.empty() || !h.ParseFromArray(parts[0].data(), static_cast<int>(parts[0].size())))
      return reject("header does not decode");
    if (h.version() != wire::VERSION_CURRENT)
      return reject("protocol version " + std::to_string(h.version()) + ", this server speaks " +
                    std::to_string(wire::VERSION_CURRENT));
    const int rank = static_cast<int>(h.rank());
    if (h.has_hello()) return on_hello(h, rank);
    if (!run_known_ || h.run_id() != run_id_)
      return reject("message from rank " + std::to_string(rank) + " of run " + std::to_string(h.run_id()) +
                    " that has not said hello");
    if (rank >= ranks_)
      return reject("rank " + std::to_string(rank) + " of a run of " + std::to_string(ranks_));
    if (!hello_.count(rank)) return reject("rank " + std::to_string(rank) + " has not said hello");
    if (h.has_config()) return on_config(h, rank);
    if (h.has_patch()) return on_patch(h, rank, parts);
    if (h.has_end_of_frame()) return on_end_of_frame(h, rank);
    if (h.has_bye()) return on_bye(h, rank);
    reject("message from rank " + std::to_string(rank) + " without a body");
  }

  void on_hello(const wire::Header& h, int rank) {
    const int size = static_cast<int>(h.hello().size());
    if (size <= 0 || rank >= size)
      return reject("hello from rank " + std::to_string(rank) + " of " + std::to_string(size));
    if (!run_known_) {
      run_known_ = true;
      run_id_ = h.run_id();
      ranks_ = size;
      assembler_.set_ranks(size);
      spdlog::info("run {:016x}: {} ranks", run_id_, size);
    } else if (h.run_id() != run_id_) {
      return reject("hello from run " + std::to_string(h.run_id()) + " while serving run " +
                    std::to_string(run_id_) + " (one run per server)");
    } else if (size != ranks_) {
      return reject("rank " + std::to_string(rank) + " says the run has " + std::to_string(size) +
                    " ranks, not " + std::to_string(ranks_));
    }
    hello_.insert(rank);
    spdlog::debug("hello from rank {} ({} pid {})", rank, h.hello().host(), h.hello().pid());
  }

  void on_config(const wire::Header& h, int rank) {
    if (rank != 0) return reject("config from rank " + std::to_string(rank) + " (only rank 0 sends it)");
    const auto& c = h.config();
    if (c.domain_size() != 3) return reject("config without a 3-d domain");
    std::map<int, std::string> res;
    for (const auto& r : c.resources()) res[static_cast<int>(r.index())] = r.content();
    try {
      run_ = make_run_config(run_id_, c.config_digest(), c.parameter_path(), c.parameter_text(),
                             {c.domain(0), c.domain(1), c.domain(2)}, c.dx(), std::move(res));
    } catch (const std::exception& e) {
      config_broken_ = true;
      spdlog::error("the run's configuration is unusable, its frames are discarded: {}", e.what());
      return;
    }
    spdlog::info("configuration {}: {} DensField(s), {} camera(s), {} resource(s), layout {}",
                 c.parameter_path(), run_->povray.densfields.size(), run_->povray.cameras.size(),
                 run_->povray.resources.size(),
                 run_->povray.layout == config::Layout::Seamless ? "seamless" : "patches");
    for (auto& f : waiting_) enqueue(std::move(f));
    waiting_.clear();
  }

  void on_patch(const wire::Header& h, int rank, std::vector<zmq::message_t>& parts) {
    const auto& p = h.patch();
    if (parts.size() != 2)
      return reject("patch from rank " + std::to_string(rank) + " with " + std::to_string(parts.size()) +
                    " parts, expected 2");
    PatchData d;
    d.rank = rank;
    d.densfield = static_cast<int>(p.densfield());
    d.patch = static_cast<int>(p.patch());
    d.box = to_box(p.box());
    if (p.type() == wire::VALUE_TYPE_FLOAT32)
      d.type = scene::ValueType::Float32;
    else if (p.type() == wire::VALUE_TYPE_FLOAT64)
      d.type = scene::ValueType::Float64;
    else
      return reject("patch with unknown value type " + std::to_string(p.type()));
    if (d.box.empty()) return reject("patch with an empty box " + d.box.str());
    if (d.patch > 1 << 20) return reject("patch number " + std::to_string(d.patch) + " is absurd");
    const std::size_t expect = static_cast<std::size_t>(d.box.cells()) * scene::value_size(d.type);
    if (parts[1].size() != expect)
      return reject("patch " + d.box.str() + " from rank " + std::to_string(rank) + " has " +
                    std::to_string(parts[1].size()) + " bytes, its box needs " + std::to_string(expect));
    d.bulk = std::make_shared<zmq::message_t>(std::move(parts[1]));
    assembler_.add_patch(p.frame(), std::move(d));
    log_abandoned();
  }

  void on_end_of_frame(const wire::Header& h, int rank) {
    const auto& e = h.end_of_frame();
    std::string why;
    auto done = assembler_.end_of_frame(rank, e.frame(), e.step(), e.patches(), e.dropped(), &why);
    if (!why.empty()) {
      std::lock_guard<std::mutex> lock(mutex_);
      ++counters_.frames_discarded;
      spdlog::warn("frame {} (step {}) discarded: {}", e.frame(), e.step(), why);
    }
    log_abandoned();
    if (!done) return;
    if (config_broken_) return;
    if (!run_) {
      // Bounded like the assembler: rank 0's configuration may arrive after other ranks' first frames.
      if (waiting_.size() >= o_.max_pending) {
        spdlog::warn("frame {} given up: no configuration from rank 0 after {} complete frames",
                     waiting_.front().frame, waiting_.size());
        waiting_.erase(waiting_.begin());
        std::lock_guard<std::mutex> lock(mutex_);
        ++counters_.frames_discarded;
      }
      waiting_.push_back(std::move(*done));
      return;
    }
    enqueue(std::move(*done));
  }

  void on_bye(const wire::Header& h, int rank) {
    bye_.insert(rank);
    const auto& b = h.bye();
    spdlog::info("rank {} closed: {} frames produced, {} sent, {} dropped", rank, b.frames_produced(),
                 b.frames_sent(), b.frames_dropped());
  }

  void log_abandoned() {
    for (auto f : assembler_.take_abandoned()) {
      std::lock_guard<std::mutex> lock(mutex_);
      ++counters_.frames_discarded;
      spdlog::warn("frame {} given up: incomplete while {} newer frames were pending", f, o_.max_pending);
    }
  }

  bool run_over() const { return run_known_ && static_cast<int>(bye_.size()) == ranks_; }

  void finish_pending() {
    if (assembler_.pending() > 0)
      spdlog::warn("{} frame(s) still incomplete at shutdown, not written", assembler_.pending());
  }

  static std::size_t bytes_of(const CompleteFrame& f) {
    std::size_t n = 0;
    for (const auto& p : f.patches) n += p.bulk->size();
    return n;
  }

  // Blocks while the writer is behind (frames or bytes): the socket stops being read and ZeroMQ pushes
  // back on the ranks. The writer is not woken per frame: waking a thread on another CPU can cost the
  // waker more than ingesting a frame (docs/BENCHMARKS.md, Machine). It polls the queue on its own timer
  // instead (write_loop) and is woken only when a backlog builds up.
  void enqueue(CompleteFrame f) {
    const std::size_t bytes = bytes_of(f);
    std::unique_lock<std::mutex> lock(mutex_);
    space_.wait(lock, [&] {
      return queue_.empty() ||
             (queue_.size() < o_.writer_queue && queued_bytes_ + bytes <= o_.writer_queue_bytes);
    });
    queue_.push_back(WriteItem{run_, std::move(f)});
    queued_bytes_ += bytes;
    if (writer_sleeping_ && (queue_.size() >= kWakeBacklog || queued_bytes_ >= o_.writer_queue_bytes / 2))
      cv_.notify_one();
  }

  void write_loop() {
    std::chrono::milliseconds poll = kPollBusy;
    for (;;) {
      WriteItem item;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        writer_sleeping_ = true;
        // Busy: poll every 1 ms; idle: back off to 16 ms (a frame after a pause is written at most
        // 16 ms late; an idle server wakes ~60 times a second).
        if (!cv_.wait_for(lock, poll, [&] { return closing_ || !queue_.empty(); }))
          poll = std::min(2 * poll, kPollIdle);
        writer_sleeping_ = false;
        if (queue_.empty() && !closing_) continue;
        poll = kPollBusy;
        if (queue_.empty()) return;
        item = std::move(queue_.front());
        queue_.pop_front();
        queued_bytes_ -= bytes_of(item.frame);
      }
      space_.notify_one();
      if (!o_.write) {
        std::lock_guard<std::mutex> lock(mutex_);
        ++counters_.frames_written;
        continue;
      }
      try {
        const WrittenFrame w = writer_.write(*item.run, item.frame);
        manifest_.add({w.frame, w.step, w.files.size(), w.bytes});
        for (const auto& p : w.problems) spdlog::warn("frame {}: {}", w.frame, p);
        spdlog::info("frame {} (step {}) written: {} file(s), {:.2f} MB", w.frame, w.step, w.files.size(),
                     w.bytes / 1e6);
        {
          std::lock_guard<std::mutex> lock(mutex_);
          ++counters_.frames_written;
        }
        if (pool_)
          for (const auto& cam : item.run->povray.cameras) pool_->submit({w.frame, cam.id});
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(mutex_);
        ++counters_.frames_discarded;
        spdlog::error("frame {} not written: {}", item.frame.frame, e.what());
      }
    }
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
  zmq::socket_t pull_;
  FrameAssembler assembler_;
  FrameWriter writer_;
  Manifest manifest_;
  std::unique_ptr<RenderPool> pool_;

  // Ingest thread state.
  bool run_known_ = false, config_broken_ = false;
  std::uint64_t run_id_ = 0;
  int ranks_ = 0;
  std::set<int> hello_, bye_;
  std::shared_ptr<const RunConfig> run_;
  std::vector<CompleteFrame> waiting_;  // complete before the configuration arrived

  // Shared with the writer thread.
  mutable std::mutex mutex_;
  std::condition_variable cv_, space_;
  std::deque<WriteItem> queue_;
  std::size_t queued_bytes_ = 0;
  bool closing_ = false, writer_sleeping_ = false;
  static constexpr std::size_t kWakeBacklog = 8;  // frames queued before the writer is woken early
  static constexpr std::chrono::milliseconds kPollBusy{1}, kPollIdle{16};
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
