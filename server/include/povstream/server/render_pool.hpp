#pragma once
// `--render local`: a pool of N povray processes rendering (frame, camera) jobs into
// png/Cam<N>_<frame>.png (written as png/.Cam<N>_<frame>.<pid>.tmp.png, then renamed).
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

// Image size limit per side (POV-Ray holds the whole picture in memory: 16384^2 is ~3 GB of RGBA floats).
inline constexpr int kMaxImageSide = 16384;

// Renders one job synchronously. Returns "" on success, else the reason with POV-Ray's error lines.
// When `cancel` becomes true POV-Ray is stopped and its temporary picture removed.
std::string render_one(const std::string& out_dir, const RenderJob& job, const RenderSettings& s,
                       const std::atomic<bool>* cancel = nullptr);

// Removes png/.Cam<N>_<frame>[.<pid>].tmp.png left by renders that were killed (their process is gone);
// temporaries of renders still running elsewhere are kept. Returns how many were removed.
std::size_t remove_stale_temporaries(const std::string& out_dir);

class RenderPool {
 public:
  RenderPool(std::string out_dir, int workers, RenderSettings settings);
  ~RenderPool();  // finishes the queued jobs (none after cancel)
  RenderPool(const RenderPool&) = delete;
  RenderPool& operator=(const RenderPool&) = delete;

  void submit(const RenderJob& job);
  void drain();  // blocks until every submitted job is done
  // Drops the queued jobs, stops the running povray processes (within kTermGrace) and blocks until they
  // are gone; jobs submitted afterwards are dropped too. Returns the jobs not rendered so far.
  std::uint64_t cancel();
  // Like drain(), but returns early (false) once `stop` is true.
  bool drain_unless(const std::atomic<bool>& stop);
  std::uint64_t rendered() const { return rendered_; }
  std::uint64_t failed() const { return failed_; }
  std::uint64_t cancelled() const { return cancelled_; }
  std::size_t stale_removed() const { return stale_removed_; }  // by the constructor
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
  std::atomic<bool> cancel_{false};
  std::size_t stale_removed_ = 0;
  std::atomic<std::uint64_t> rendered_{0}, failed_{0}, cancelled_{0};
  std::function<void(const RenderJob&, const std::string&)> on_done_;
  std::vector<std::thread> threads_;
};

}  // namespace povstream::server
