#pragma once
// `--render local`: a pool of N povray processes rendering (frame, camera) jobs into
// png/Cam<N>_<frame>.png (written as a temporary file, then renamed).
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace povstream::server {

struct RenderSettings {
  int width = 640;
  int height = 480;
  double antialias = 0.0;  // 0: off; else POV-Ray's +A threshold
  int quality = 9;         // POV-Ray +Q
  int threads = 0;         // POV-Ray +WT per process; 0: cores / workers
  std::chrono::milliseconds timeout{std::chrono::minutes(10)};
};

struct RenderJob {
  std::uint64_t frame = 0;
  int camera = 0;
};

std::string png_path(int camera, std::uint64_t frame);  // relative: png/Cam<N>_<frame>.png

// Renders one job synchronously. Returns "" on success, else the reason with POV-Ray's error lines.
std::string render_one(const std::string& out_dir, const RenderJob& job, const RenderSettings& s);

class RenderPool {
 public:
  RenderPool(std::string out_dir, int workers, RenderSettings settings);
  ~RenderPool();  // finishes the queued jobs
  RenderPool(const RenderPool&) = delete;
  RenderPool& operator=(const RenderPool&) = delete;

  void submit(const RenderJob& job);
  void drain();  // blocks until every submitted job is done
  std::uint64_t rendered() const { return rendered_; }
  std::uint64_t failed() const { return failed_; }
  // Called (from a worker) after each job; for progress display.
  void on_done(std::function<void(const RenderJob&, const std::string& error)> f) { on_done_ = std::move(f); }

 private:
  void work();
  std::string out_;
  RenderSettings settings_;
  std::mutex mutex_;
  std::condition_variable wake_, idle_;
  std::deque<RenderJob> queue_;
  int busy_ = 0;
  bool stop_ = false;
  std::atomic<std::uint64_t> rendered_{0}, failed_{0};
  std::function<void(const RenderJob&, const std::string&)> on_done_;
  std::vector<std::thread> threads_;
};

}  // namespace povstream::server
