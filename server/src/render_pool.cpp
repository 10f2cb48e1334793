#include "povstream/server/render_pool.hpp"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>

#include "povstream/server/process.hpp"
#include "render_backend.hpp"

namespace povstream::server {
namespace fs = std::filesystem;

std::string png_path(int camera, std::uint64_t frame) {
  return "png/Cam" + std::to_string(camera) + "_" + std::to_string(frame) + ".png";
}

std::string log_path(int camera, std::uint64_t frame) {
  return "log/render_" + std::to_string(frame) + "_" + std::to_string(camera) + ".log";
}

RenderSettings CameraSettings::apply(RenderSettings s) const {
  if (width) s.width = *width;
  if (height) s.height = *height;
  if (quality) s.quality = *quality;
  if (antialias) s.antialias = *antialias;
  if (photons) s.photons = *photons;
  if (area_lights) s.area_lights = *area_lights;
  return s;
}

std::pair<int, CameraSettings> parse_camera_settings(const std::string& text) {
  const auto bad = [&](const std::string& why) {
    return std::invalid_argument("'" + text + "': " + why +
                                 " (expected N:size=WxH,antialias=A,quality=Q,photons=on|off,area_lights=L)");
  };
  const auto colon = text.find(':');
  if (colon == std::string::npos || colon == 0) throw bad("no camera number before ':'");
  const std::string cam = text.substr(0, colon);
  if (cam.find_first_not_of("0123456789") != std::string::npos || cam.size() > 7)
    throw bad("camera '" + cam + "' is not a camera number");
  CameraSettings c;
  std::istringstream items(text.substr(colon + 1));
  std::string item;
  int n = 0;
  while (std::getline(items, item, ',')) {
    const auto eq = item.find('=');
    if (eq == std::string::npos) throw bad("'" + item + "' is not KEY=VALUE");
    const std::string k = item.substr(0, eq), v = item.substr(eq + 1);
    std::istringstream in(v);
    if (k == "size") {
      long long w = 0, h = 0;
      char x = 0;
      if (!(in >> w >> x >> h) || (x != 'x' && x != 'X') || in.peek() != EOF || w < 1 || h < 1 ||
          w > kMaxImageSide || h > kMaxImageSide)
        throw bad("size '" + v + "' is not WIDTHxHEIGHT with sides 1.." + std::to_string(kMaxImageSide));
      c.width = static_cast<int>(w);
      c.height = static_cast<int>(h);
    } else if (k == "antialias") {
      double a = -1;
      if (!(in >> a) || in.peek() != EOF || !(a >= 0 && a <= 3))
        throw bad("antialias '" + v + "' is not a threshold 0..3 (0: off)");
      c.antialias = a;
    } else if (k == "quality") {
      int q = -1;
      if (!(in >> q) || in.peek() != EOF || q < 0 || q > 11) throw bad("quality '" + v + "' is not 0..11");
      c.quality = q;
    } else if (k == "photons") {
      if (v != "on" && v != "off") throw bad("photons '" + v + "' is not on or off");
      c.photons = v == "on";
    } else if (k == "area_lights") {
      long long a = -1;
      if (!(in >> a) || in.peek() != EOF) throw bad("area_lights '" + v + "' is not a whole number");
      if (const std::string why = area_lights_problem(a); !why.empty()) throw bad("area_lights " + why);
      c.area_lights = static_cast<int>(a);
    } else {
      throw bad("unknown key '" + k + "'");
    }
    ++n;
  }
  if (n == 0) throw bad("no setting after ':'");
  return {std::stoi(cam), c};
}

std::string area_lights_problem(long long n) {
  if (n == 0 || (n >= 2 && n <= kMaxAreaLights)) return {};
  const std::string range = "must be 0 (point lights) or 2.." + std::to_string(kMaxAreaLights) + " samples per side";
  if (n == 1) return range + ", got 1 (one sample is a point light)";
  return range + ", got " + std::to_string(n);
}

RenderBackend parse_backend(const std::string& name) {
  if (name == "none") return RenderBackend::None;
  if (name == "local") return RenderBackend::Local;
  if (name == "slurm") return RenderBackend::Slurm;
  throw std::invalid_argument("unknown render backend '" + name + "' (none, local or slurm)");
}

std::string backend_name(RenderBackend b) {
  switch (b) {
    case RenderBackend::None:
      return "none";
    case RenderBackend::Local:
      return "local";
    case RenderBackend::Slurm:
      return "slurm";
  }
  return "?";
}

namespace detail {

std::string temporary_png(const RenderJob& job) {
  return "png/.Cam" + std::to_string(job.camera) + "_" + std::to_string(job.frame) + "." +
         std::to_string(getpid()) + ".tmp.png";
}

std::vector<std::string> povray_argv(const RenderJob& job, const RenderSettings& s, const std::string& output,
                                     const std::string& scene) {
  std::vector<std::string> argv{
      "povray", "+I" + (scene.empty() ? "Cam" + std::to_string(job.camera) + ".pov" : scene), "+O" + output, "+W" + std::to_string(s.width),
      "+H" + std::to_string(s.height), "+Q" + std::to_string(s.quality), "+FN", "-D", "-P",
      // No statistics, render or debug streams. Not -GA: that also drops the
      // parser's "File 'x' line N: Parse Error" line, which +GF does not bring back.
      "-GS", "-GR", "-GD", "Declare=timestep=" + std::to_string(job.frame),
      std::string("Declare=povstream_photons=") + (s.photons ? "1" : "0")};
  if (!s.legends) argv.push_back("Declare=povstream_legends=0");
  if (!s.stamp) argv.push_back("Declare=povstream_stamp=0");
  if (s.area_lights > 0) argv.push_back("Declare=povstream_area_lights=" + std::to_string(s.area_lights));
  if (s.antialias > 0) argv.push_back("+A" + std::to_string(s.antialias));
  if (s.threads > 0) argv.push_back("+WT" + std::to_string(s.threads));
  return argv;
}

std::string join_command(const std::vector<std::string>& argv) {
  std::string s;
  for (const auto& a : argv) s += (s.empty() ? "" : " ") + a;
  return s;
}

std::string error_lines(const std::string& output) {
  std::istringstream in(output);
  std::string line, out;
  bool in_error = false;
  while (std::getline(in, line)) {
    if (in_error && !line.empty() && line[0] == ' ') {
      out += line;  // POV-Ray wraps long messages onto lines that start with a space
    } else if (line.find("rror") != std::string::npos || line.find("File '") != std::string::npos) {
      out += (out.empty() ? "" : " | ") + line;
      in_error = true;
    } else {
      in_error = false;
    }
  }
  return out.empty() ? output.substr(output.size() > 400 ? output.size() - 400 : 0) : out;
}

std::string png_problem(const std::string& path) {
  static const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  static const unsigned char iend[12] = {0, 0, 0, 0, 'I', 'E', 'N', 'D', 0xae, 0x42, 0x60, 0x82};
  std::ifstream in(path, std::ios::binary);
  if (!in) return "cannot open " + path;
  unsigned char head[8] = {}, tail[12] = {};
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < static_cast<std::streamoff>(sizeof head + sizeof tail))
    return path + " is not a whole PNG (" + std::to_string(size) + " bytes)";
  in.seekg(0);
  in.read(reinterpret_cast<char*>(head), sizeof head);
  in.seekg(size - static_cast<std::streamoff>(sizeof tail));
  in.read(reinterpret_cast<char*>(tail), sizeof tail);
  if (!in) return "cannot read " + path;
  if (std::memcmp(head, sig, sizeof sig) != 0) return path + " is not a PNG";
  if (std::memcmp(tail, iend, sizeof iend) != 0) return path + " is truncated (no IEND chunk at its end)";
  return {};
}

void remove_temporary_png(const std::string& path) {
  std::error_code ec;
  fs::remove(path, ec);
  fs::remove(fs::path(path).replace_extension(".pov-state"), ec);
}

RenderOutcome run_povray(const std::string& out_dir, const std::vector<std::string>& argv,
                         const std::string& picture, std::chrono::milliseconds timeout,
                         const std::atomic<bool>* cancel) {
  RenderOutcome o;
  o.command = join_command(argv);
  const auto t0 = std::chrono::steady_clock::now();
  const ProcessResult r = run_process(argv, out_dir, timeout, cancel);
  o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  o.exit_code = r.exit_code;
  o.output = r.output;
  const fs::path tmp = fs::path(out_dir) / picture;
  const auto fail = [&](std::string state, std::string error) {
    remove_temporary_png(tmp.string());
    o.state = std::move(state);
    o.error = std::move(error);
    return o;
  };
  if (r.cancelled) return fail("CANCELLED", "cancelled");
  if (r.timed_out)
    return fail("TIMEOUT", "povray timed out after " + std::to_string(timeout.count() / 1000) + " s");
  if (r.exit_code != 0 || !fs::exists(tmp))
    return fail("FAILED",
                "povray failed (exit " + std::to_string(r.exit_code) + "): " + error_lines(r.output));
  if (const std::string bad = png_problem(tmp.string()); !bad.empty())
    return fail("FAILED", "povray exited 0 but " + bad);
  o.state = "COMPLETED";
  return o;
}

RenderOutcome render_local(const std::string& out_dir, const RenderJob& job, const RenderSettings& s,
                           const std::atomic<bool>* cancel) {
  std::error_code ec;
  fs::create_directories(fs::path(out_dir) / "png", ec);
  const std::string tmp_rel = temporary_png(job);
  RenderOutcome o = run_povray(out_dir, povray_argv(job, s, tmp_rel), tmp_rel, s.timeout, cancel);
  if (!o.error.empty()) return o;
  fs::rename(fs::path(out_dir) / tmp_rel, fs::path(out_dir) / png_path(job.camera, job.frame), ec);
  if (ec) {
    remove_temporary_png((fs::path(out_dir) / tmp_rel).string());
    o.state = "FAILED";
    o.error = "cannot rename " + tmp_rel + ": " + ec.message();
  }
  return o;
}

}  // namespace detail

std::size_t remove_stale_temporaries(const std::string& out_dir) {
  const std::regex re("\\.Cam[0-9]+_[0-9]+(\\.([0-9]+))?\\.tmp\\.(png|pov-state)");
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
    // POV-Ray's .pov-state of a killed render goes too; the count is of pictures.
    if (fs::remove(e.path(), rm) && m[3] == "png") ++removed;
  }
  return removed;
}

std::string render_one(const std::string& out_dir, const RenderJob& job, const RenderSettings& s,
                       const std::atomic<bool>* cancel) {
  return detail::render_local(out_dir, job, s, cancel).error;
}

namespace {
RenderQueueOptions local_options(int workers, RenderSettings settings) {
  RenderQueueOptions o;
  o.workers = workers;
  o.settings = settings;
  return o;
}
}  // namespace

RenderPool::RenderPool(std::string out_dir, int workers, RenderSettings settings)
    : RenderPool(std::move(out_dir), local_options(workers, settings)) {}

RenderPool::RenderPool(std::string out_dir, RenderQueueOptions options)
    : out_(std::move(out_dir)), o_(options) {
  if (o_.backend == RenderBackend::None)
    throw std::invalid_argument("a render queue needs a backend, not none");
  stale_removed_ = remove_stale_temporaries(out_);
  std::error_code ec;
  fs::create_directories(fs::path(out_) / "log", ec);
  const int workers = std::max(1, o_.workers);
  if (o_.settings.threads <= 0)
    o_.settings.threads = o_.backend == RenderBackend::Slurm
                              ? 1
                              : std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / workers);
  o_.retries = std::clamp(o_.retries, 0, kMaxRetries);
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

RenderPool::Key RenderPool::key(const RenderJob& j) const {
  const std::uint64_t f = o_.order == RenderOrder::NewestFirst ? UINT64_MAX - j.frame : j.frame;
  return {j.attempt, f, j.camera};
}

void RenderPool::submit(const RenderJob& job) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (cancel_) {
      ++cancelled_;
      return;
    }
    RenderJob j = job;
    j.attempt = 1;
    // The same picture asked for twice while queued is rendered once.
    if (!queue_.emplace(key(j), j).second) return;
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

RenderOutcome RenderPool::attempt(const RenderJob& job) {
  RenderSettings s = o_.settings;
  if (auto c = o_.cameras.find(job.camera); c != o_.cameras.end()) s = c->second.apply(s);
  if (o_.backend == RenderBackend::Slurm) return detail::render_slurm(out_, job, s, o_.slurm, cancel_);
  return detail::render_local(out_, job, s, &cancel_);
}

// The job's log holds every attempt of its last run (the first attempt starts it afresh); jobs.tsv one
// line per attempt, in the order they ended.
void RenderPool::record(const RenderJob& job, const RenderOutcome& r) {
  const fs::path log = fs::path(out_) / log_path(job.camera, job.frame);
  {
    std::ofstream f(log, job.attempt == 1 ? std::ios::trunc : std::ios::app);
    f << "# attempt " << job.attempt << " of " << (o_.retries + 1) << ", " << backend_name(o_.backend)
      << (r.job_id.empty() ? "" : " job " + r.job_id) << ": " << r.command << "\n"
      << r.output << (r.output.empty() || r.output.back() == '\n' ? "" : "\n") << "# " << r.state << ", exit "
      << r.exit_code << ", " << r.seconds << " s" << (r.error.empty() ? "" : ": " + r.error) << "\n";
  }
  std::lock_guard<std::mutex> lock(record_mutex_);
  const fs::path tsv = fs::path(out_) / kJobsFile;
  const bool fresh = !fs::exists(tsv);
  std::ofstream f(tsv, std::ios::app);
  if (fresh) f << "# frame\tcamera\tattempt\tbackend\tjob_id\tstate\texit\tseconds\tpng\tlog\terror\n";
  std::string error = r.error;
  for (char& c : error)
    if (c == '\t' || c == '\n') c = ' ';
  char secs[32];
  std::snprintf(secs, sizeof secs, "%.3f", r.seconds);
  f << job.frame << '\t' << job.camera << '\t' << job.attempt << '\t' << backend_name(o_.backend) << '\t'
    << (r.job_id.empty() ? "-" : r.job_id) << '\t' << r.state << '\t' << r.exit_code << '\t' << secs << '\t'
    << (r.error.empty() ? png_path(job.camera, job.frame) : "-") << '\t' << log_path(job.camera, job.frame)
    << '\t' << (error.empty() ? "-" : error) << '\n';
}

void RenderPool::work() {
  for (;;) {
    RenderJob job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stop requested and nothing left
      job = queue_.begin()->second;
      queue_.erase(queue_.begin());
      ++busy_;
    }
    const RenderOutcome r = attempt(job);
    record(job, r);
    bool requeued = false;
    if (!r.error.empty() && cancel_) {
      ++cancelled_;  // stopped on purpose: not a failure of the scene
    } else if (!r.error.empty() && job.attempt <= o_.retries) {
      if (on_retry_) on_retry_(job, r.error);
      RenderJob again = job;
      ++again.attempt;
      std::lock_guard<std::mutex> lock(mutex_);
      if (cancel_) {
        ++cancelled_;
      } else {
        ++retried_;
        queue_.emplace(key(again), again);
        requeued = true;
      }
    } else {
      (r.error.empty() ? rendered_ : failed_)++;
      if (on_done_) on_done_(job, r.error);
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      --busy_;
    }
    if (requeued) wake_.notify_one();
    idle_.notify_all();
  }
}

}  // namespace povstream::server
