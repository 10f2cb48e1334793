#include "povstream/server/render_pool.hpp"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <filesystem>
#include <regex>
#include <sstream>

#include "povstream/server/process.hpp"

namespace povstream::server {
namespace fs = std::filesystem;

std::string png_path(int camera, std::uint64_t frame) {
  return "png/Cam" + std::to_string(camera) + "_" + std::to_string(frame) + ".png";
}

namespace {

// POV-Ray's own messages for the lines that matter: errors and the file/line they name.
std::string error_lines(const std::string& output) {
  std::istringstream in(output);
  std::string line, out;
  while (std::getline(in, line)) {
    if (line.find("rror") != std::string::npos || line.find("File '") != std::string::npos ||
        line.find("#error") != std::string::npos)
      out += (out.empty() ? "" : " | ") + line;
  }
  return out.empty() ? output.substr(output.size() > 400 ? output.size() - 400 : 0) : out;
}

}  // namespace

std::size_t remove_stale_temporaries(const std::string& out_dir) {
  const std::regex re("\\.Cam[0-9]+_[0-9]+(\\.([0-9]+))?\\.tmp\\.png");
  std::size_t removed = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(fs::path(out_dir) / "png", ec)) {
    std::smatch m;
    const std::string name = e.path().filename().string();
    if (!std::regex_match(name, m, re)) continue;
    // The pid in the name is the render's; while that process lives the file may be in use.
    if (m[2].matched) {
      const long pid = std::stol(m[2]);
      if (pid == getpid() || kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;
    }
    std::error_code rm;
    if (fs::remove(e.path(), rm)) ++removed;
  }
  return removed;
}

std::string render_one(const std::string& out_dir, const RenderJob& job, const RenderSettings& s,
                       const std::atomic<bool>* cancel) {
  std::error_code ec;
  fs::create_directories(fs::path(out_dir) / "png", ec);
  const std::string final_rel = png_path(job.camera, job.frame);
  const std::string tmp_rel = "png/.Cam" + std::to_string(job.camera) + "_" + std::to_string(job.frame) +
                              "." + std::to_string(getpid()) + ".tmp.png";
  std::vector<std::string> argv{"povray",
                                "+ICam" + std::to_string(job.camera) + ".pov",
                                "+O" + tmp_rel,
                                "+W" + std::to_string(s.width),
                                "+H" + std::to_string(s.height),
                                "+Q" + std::to_string(s.quality),
                                "+FN",
                                "-D",
                                "-P",
                                "-GA",  // no statistics/banners on the console; errors still come
                                "+GF",
                                "Declare=timestep=" + std::to_string(job.frame)};
  if (s.antialias > 0) argv.push_back("+A" + std::to_string(s.antialias));
  if (s.threads > 0) argv.push_back("+WT" + std::to_string(s.threads));
  const ProcessResult r = run_process(argv, out_dir, s.timeout, cancel);
  if (r.cancelled) {
    fs::remove(fs::path(out_dir) / tmp_rel, ec);
    return "cancelled";
  }
  if (r.timed_out) {
    fs::remove(fs::path(out_dir) / tmp_rel, ec);
    return "povray timed out after " + std::to_string(s.timeout.count() / 1000) + " s";
  }
  if (r.exit_code != 0 || !fs::exists(fs::path(out_dir) / tmp_rel)) {
    fs::remove(fs::path(out_dir) / tmp_rel, ec);
    return "povray failed (exit " + std::to_string(r.exit_code) + "): " + error_lines(r.output);
  }
  fs::rename(fs::path(out_dir) / tmp_rel, fs::path(out_dir) / final_rel, ec);
  if (ec) return "cannot rename " + tmp_rel + ": " + ec.message();
  return "";
}

RenderPool::RenderPool(std::string out_dir, int workers, RenderSettings settings)
    : out_(std::move(out_dir)), settings_(settings) {
  stale_removed_ = remove_stale_temporaries(out_);
  workers = std::max(1, workers);
  if (settings_.threads <= 0)
    settings_.threads = std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / workers);
  for (int i = 0; i < workers; ++i) threads_.emplace_back([this] { work(); });
}

RenderPool::~RenderPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (auto& t : threads_) t.join();
}

void RenderPool::submit(const RenderJob& job) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (cancel_) {
      ++cancelled_;
      return;
    }
    queue_.push_back(job);
  }
  wake_.notify_one();
}

void RenderPool::drain() {
  std::unique_lock<std::mutex> lock(mutex_);
  idle_.wait(lock, [&] { return queue_.empty() && busy_ == 0; });
}

bool RenderPool::drain_unless(const std::atomic<bool>& stop) {
  std::unique_lock<std::mutex> lock(mutex_);
  // The flag is set by a signal handler, which cannot notify: look at it every 100 ms.
  while (!idle_.wait_for(lock, std::chrono::milliseconds(100), [&] { return queue_.empty() && busy_ == 0; }))
    if (stop.load()) return false;
  return true;
}

std::uint64_t RenderPool::cancel() {
  std::unique_lock<std::mutex> lock(mutex_);
  cancel_ = true;
  cancelled_ += queue_.size();
  queue_.clear();
  idle_.wait(lock, [&] { return busy_ == 0; });
  return cancelled_;
}

void RenderPool::work() {
  for (;;) {
    RenderJob job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stop requested and nothing left
      job = queue_.front();
      queue_.pop_front();
      ++busy_;
    }
    const std::string error = render_one(out_, job, settings_, &cancel_);
    if (!error.empty() && cancel_)
      ++cancelled_;  // stopped on purpose: not a failure of the scene
    else {
      (error.empty() ? rendered_ : failed_)++;
      if (on_done_) on_done_(job, error);
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      --busy_;
    }
    idle_.notify_all();
  }
}

}  // namespace povstream::server
