#pragma once
// The render queue: (frame, camera) jobs, ordered by priority, retried on failure, run by a backend:
//   local: a pool of N povray processes on this machine;
//   slurm: one sbatch job per render against the cluster's slurmctld, at most N in the batch system at
//          once, followed with squeue and `scontrol show job` (sacct when the job has left slurmctld).
// Pictures go to png/Cam<N>_<frame>.png: POV-Ray writes png/.Cam<N>_<frame>.<pid>.tmp.png (pid: this
// process's), renamed when the render succeeded, so a picture in png/ is always complete.
// Every attempt is kept: POV-Ray's output in log/render_<frame>_<cam>.log (all attempts of the job's
// last run) and one line in log/jobs.tsv (frame, camera, attempt, backend, job id, state, exit status,
// seconds, error).
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

namespace povstream::server {

struct RenderSettings {
  int width = 640;
  int height = 480;
  double antialias = 0.0;  // 0: off; else POV-Ray's +A threshold
  int quality = 9;         // POV-Ray +Q
  int threads = 0;  // POV-Ray +WT per render (slurm: also --cpus-per-task); 0: local cores / workers, slurm 1
  // POV-Ray has no switch for photons: every render declares povstream_photons (1 or 0); Globals.inc writes
  // every vis type's photons block inside `#if (povstream_photons) ... #end`, and a user's resource may
  // test it too.
  bool photons = true;
  // The overlay (docs/SCENE.md, "Legends and the frame stamp"): off declares povstream_legends or
  // povstream_stamp 0; on leaves them to the scene (Globals.inc: legends on, the stamp as the povray block says).
  bool legends = true, stamp = true;
  // Soft shadows (docs/SCENE.md, "Lights"): N > 0 declares povstream_area_lights N, which turns each of the
  // scene's point lights into a disc of N x N samples; 0 leaves them point lights.
  int area_lights = 0;
  std::chrono::milliseconds timeout{std::chrono::minutes(10)};  // per attempt (slurm: the job's --time)
};

// One camera's departures from the queue's settings (--cam-settings).
struct CameraSettings {
  std::optional<int> width, height, quality;
  std::optional<double> antialias;
  std::optional<bool> photons;
  std::optional<int> area_lights;
  RenderSettings apply(RenderSettings s) const;
};

// "N:size=WxH,antialias=A,quality=Q,photons=on|off,area_lights=L" (any of the keys, at least one)
// -> {N, settings}.
// Throws std::invalid_argument naming the part that is wrong.
std::pair<int, CameraSettings> parse_camera_settings(const std::string& text);

enum class RenderBackend { None, Local, Slurm };
enum class RenderOrder {
  InOrder,     // oldest frame first (a movie grows from its start)
  NewestFirst  // the latest frame first (watching a running job)
};
RenderBackend parse_backend(const std::string& name);  // none | local | slurm; throws std::invalid_argument
std::string backend_name(RenderBackend b);

struct SlurmSettings {
  std::string partition;                 // "" : the cluster's default
  std::vector<std::string> sbatch_args;  // passed to every sbatch as they are (--account=..., --qos=...)
  std::chrono::milliseconds poll{1000};  // squeue interval per job in flight
};

struct RenderQueueOptions {
  RenderBackend backend = RenderBackend::Local;
  int workers = 1;          // local: povray processes at once; slurm: jobs in the batch system at once
  RenderSettings settings;  // the queue's
  std::map<int, CameraSettings> cameras;  // per camera id, over `settings`
  RenderOrder order = RenderOrder::InOrder;
  int retries = 1;  // further attempts of a failed render; first attempts of other jobs go before them
  SlurmSettings slurm;
};

struct RenderJob {
  std::uint64_t frame = 0;
  int camera = 0;
  int attempt = 1;  // set by the queue
};

std::string png_path(int camera, std::uint64_t frame);  // relative: png/Cam<N>_<frame>.png
std::string log_path(int camera, std::uint64_t frame);  // relative: log/render_<frame>_<cam>.log
inline constexpr const char* kJobsFile = "log/jobs.tsv";

// Image size limit per side (POV-Ray holds the whole picture in memory: 16384^2 is ~3 GB of RGBA floats).
inline constexpr int kMaxImageSide = 16384;
inline constexpr int kMaxRetries = 10;
// Area light samples per side: 0 (point lights) or 2..kMaxAreaLights. One sample is a point light that
// costs more; beyond 64 x 64 shadow rays per light and pixel the penumbra shows no more detail.
inline constexpr int kMaxAreaLights = 64;
// "" if n is a valid --area-lights value, else why not.
std::string area_lights_problem(long long n);

// One attempt of a render, whatever ran it.
struct RenderOutcome {
  std::string error;    // "" on success, else the reason with POV-Ray's error lines
  std::string state;    // COMPLETED, FAILED, TIMEOUT, CANCELLED (slurm: the job's state)
  int exit_code = -1;   // POV-Ray's (or the batch job's) exit status, -1 if none
  std::string job_id;   // slurm's job id, "" for local
  std::string command;  // what ran (the povray command line)
  std::string output;   // POV-Ray's output
  double seconds = 0;
};

// Renders one job locally, synchronously. Returns "" on success, else the reason with POV-Ray's error
// lines. When `cancel` becomes true POV-Ray is stopped and its temporary picture removed.
std::string render_one(const std::string& out_dir, const RenderJob& job, const RenderSettings& s,
                       const std::atomic<bool>* cancel = nullptr);

// Removes png/.Cam<N>_<frame>[.<pid>].tmp.png left by renders that were killed (their process is gone),
// and POV-Ray's .tmp.pov-state beside them; temporaries of renders still running elsewhere are kept.
// Returns how many pictures were removed.
std::size_t remove_stale_temporaries(const std::string& out_dir);

class RenderPool {
 public:
  RenderPool(std::string out_dir, int workers, RenderSettings settings);  // local
  RenderPool(std::string out_dir, RenderQueueOptions options);
  ~RenderPool();  // finishes the queued jobs (none after cancel)
  RenderPool(const RenderPool&) = delete;
  RenderPool& operator=(const RenderPool&) = delete;

  void submit(const RenderJob& job);
  void drain();  // blocks until every submitted job is done
  // Drops the queued jobs, stops the running renders (povray within kTermGrace; slurm: scancel) and
  // blocks until they are gone; jobs submitted afterwards are dropped too. Returns the jobs not rendered.
  std::uint64_t cancel();
  // Like drain(), but returns early (false) once `stop` is true.
  bool drain_unless(const std::atomic<bool>& stop);
  std::uint64_t rendered() const { return rendered_; }
  std::uint64_t failed() const { return failed_; }  // after their last attempt
  std::uint64_t retried() const { return retried_; }
  std::uint64_t cancelled() const { return cancelled_; }
  std::size_t stale_removed() const { return stale_removed_; }  // by the constructor
  const RenderQueueOptions& options() const { return o_; }
  // Called (from a worker) after each job's last attempt; for progress display.
  void on_done(std::function<void(const RenderJob&, const std::string& error)> f) { on_done_ = std::move(f); }
  // Called (from a worker) when a failed attempt is queued again.
  void on_retry(std::function<void(const RenderJob&, const std::string& error)> f) {
    on_retry_ = std::move(f);
  }

 private:
  // Queue order: first attempts before retries, then the frame order, then the camera.
  using Key = std::tuple<int, std::uint64_t, int>;
  Key key(const RenderJob& j) const;
  void work();
  RenderOutcome attempt(const RenderJob& job);
  void record(const RenderJob& job, const RenderOutcome& r);
  std::string out_;
  RenderQueueOptions o_;
  std::mutex mutex_, record_mutex_;
  std::condition_variable wake_, idle_;
  std::map<Key, RenderJob> queue_;
  int busy_ = 0;
  bool stop_ = false;
  std::atomic<bool> cancel_{false};
  std::size_t stale_removed_ = 0;
  std::atomic<std::uint64_t> rendered_{0}, failed_{0}, retried_{0}, cancelled_{0};
  std::function<void(const RenderJob&, const std::string&)> on_done_, on_retry_;
  std::vector<std::thread> threads_;
};

}  // namespace povstream::server
