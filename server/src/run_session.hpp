#pragma once
// One run on a standing server: its protocol state (Ingest), and once rank 0's configuration has come,
// its directory (run_dir.hpp), frame pipeline and manifest, render pool and preview lane. The server
// routes every message by its header's run id to the run's RunSession; a RunSession ends when every rank of
// its run said Bye (it is then flushed and removed) or when the server stops.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>
#include <zmq.hpp>

#include "ingest.hpp"
#include "povstream/server/frame_pipeline.hpp"
#include "povstream/server/preview.hpp"
#include "povstream/server/render_pool.hpp"
#include "povstream/server/server.hpp"
#include "run_dir.hpp"

namespace povstream::server {
namespace cluster {
class Job;
struct JobEvent;
}

struct RunSessionCounters {
  std::uint64_t frames_written = 0, frames_discarded = 0, frames_repeated = 0;
  std::uint64_t renders_ok = 0, renders_failed = 0, renders_not_done = 0;
  std::uint64_t previews_ok = 0, previews_skipped = 0, previews_failed = 0;
};

struct RunSessionEnv {
  zmq::socket_t* router = nullptr;
  const ServeOptions* options = nullptr;  // its `ingest` for the run's Ingest
  std::function<void(const std::string&)> reject;
  // Chooses the run's directory and marks it in use (called once, on the ingest thread).
  std::function<RunDir(std::uint64_t run_id, const RunConfig&)> claim_dir;
  // The preview lane made at startup for runs writing to --out itself (it checks --preview early and
  // shows a page before the first run); taken by the first run that writes there. May be null.
  std::function<std::unique_ptr<PreviewLane>()> take_root_preview;
  // A K-process job (null: this is the one server process). Frames go to the job, which hands the ones
  // decided to the pipeline; process 0 chooses the directory and renders, the others only write.
  cluster::Job* job = nullptr;
};

class RunSession {
 public:
  RunSession(std::uint64_t run_id, RunSessionEnv env);
  ~RunSession();  // close(true) if not closed
  RunSession(const RunSession&) = delete;
  RunSession& operator=(const RunSession&) = delete;

  // Ingest thread only.
  void handle(const wire::Header& h, std::vector<zmq::message_t>& parts);
  void send_due_acks(std::chrono::steady_clock::time_point now);
  bool over() const;  // every rank said Bye (a K-process job: process 0 said the run is done)
  // A K-process job's word about this run (RunStart on processes other than 0, Expect).
  void on_job_event(const cluster::JobEvent& e);
  std::chrono::steady_clock::time_point last_message() const { return last_message_; }
  // Whether the last handle() call rejected its message (a refused first Hello leaves no session).
  bool last_rejected() const { return last_rejected_; }
  std::size_t not_written() const;  // incomplete frames and frames waiting for the configuration (logged)

  // Any thread. Stops povray (a stop request comes first: renders go before reading what is left).
  void cancel_renders();
  // Writes every delivered frame, then renders them (unless interrupted: the renders not done are
  // counted) and stops. Idempotent.
  void close(bool interrupted);

  RunSessionCounters counters() const;
  std::uint64_t run_id() const { return run_id_; }
  std::string dir() const;  // "" until the run's directory is chosen

 private:
  void deliver(std::shared_ptr<const RunConfig> run, CompleteFrame f);
  void open_outputs(const RunConfig& run);
  void ensure_outputs(const RunConfig& run);  // opens them once; a failure is logged and the run's frames lost
  void configured(const wire::Header& config, std::shared_ptr<const RunConfig> run);  // process 0 of a job
  void attach_to_job();
  void offer_preview(const RunConfig& run, const WrittenFrame& w);

  std::uint64_t run_id_;
  RunSessionEnv env_;
  std::uint32_t ranks_ = 0;  // from the first accepted Hello
  bool last_rejected_ = false, broken_ = false;
  std::chrono::steady_clock::time_point last_message_ = std::chrono::steady_clock::now();
  std::atomic<std::uint64_t> lost_{0};  // frames discarded here: the run's directory could not be made

  mutable std::mutex mutex_;  // the outputs below are made on the ingest thread and read by counters()
  std::string dir_;
  std::unique_ptr<RenderPool> pool_;
  std::unique_ptr<PreviewLane> preview_;  // before pipeline_: the pipeline's writers offer it frames
  std::unique_ptr<FramePipeline> pipeline_;
  std::atomic<bool> preview_camera_warned_{false};
  bool closed_ = false;
  bool share_over_said_ = false;  // a K-process job: told the job this share is done
  bool resume_ = false;           // the directory was there: the run resumes
  std::shared_ptr<const RunConfig> job_run_;  // a K-process job: the run's configuration, once known
  std::uint64_t not_rendered_ = 0;

  Ingest ingest_;  // last: its callbacks use the members above
};

}  // namespace povstream::server
