#include "run_session.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <thread>

#include "cluster/job.hpp"
#include "decode.hpp"

namespace povstream::server {
namespace fs = std::filesystem;

RunSession::RunSession(std::uint64_t run_id, RunSessionEnv env)
    : run_id_(run_id),
      env_(std::move(env)),
      ingest_(
          *env_.router, env_.options->ingest,
          [this](const std::string& why) {
            last_rejected_ = true;
            env_.reject(why);
          },
          [this](std::shared_ptr<const RunConfig> run, CompleteFrame f) {
            deliver(std::move(run), std::move(f));
          }) {
  if (cluster::Job* job = env_.job) {
    ingest_.on_discarded([this, job](std::uint64_t frame, std::int64_t step, bool empty) {
      job->report(run_id_, frame, step, empty ? cluster::Part::Empty : cluster::Part::Lost);
    });
    ingest_.on_configured([this](const wire::Header& h, std::shared_ptr<const RunConfig> run) {
      configured(h, std::move(run));
    });
  }
}

bool RunSession::over() const {
  if (env_.job) return env_.job->run_done(run_id_);
  return ingest_.run_over();
}

void RunSession::send_due_acks(std::chrono::steady_clock::time_point now) {
  ingest_.send_due_acks(now);
  // The share is over once every frame of it has been reported: a process that learns the run's
  // configuration (RunStart) after its ranks said Bye still holds their frames (waiting), and process 0
  // would decide them without this process's part.
  if (env_.job && !share_over_said_ && ingest_.run_over() && job_run_ && ingest_.waiting() == 0) {
    share_over_said_ = true;
    env_.job->share_over(run_id_);
  }
}

// Process 0 of a K-process job: the run's outputs are opened as soon as its configuration is in, and the
// others are told the run, its directory and its configuration.
void RunSession::configured(const wire::Header& h, std::shared_ptr<const RunConfig> run) {
  job_run_ = run;  // before the pipeline is attached: frames decided from then on are written with it
  if (!env_.job->leader()) return;
  ensure_outputs(*run);
  env_.job->start_run(run_id_, ranks_ ? ranks_ : h.rank() + 1, dir(), resume_, h.SerializeAsString());
  attach_to_job();
}

void RunSession::attach_to_job() {
  cluster::RunSink sink;
  FramePipeline* p = pipeline_.get();
  std::shared_ptr<const RunConfig>* run = &job_run_;
  sink.enqueue = [p, run](CompleteFrame f) {
    if (p && *run) p->enqueue(*run, std::move(f));
  };
  sink.taken = [p](std::uint64_t frame) { return p && p->taken(frame); };
  sink.write_incomplete = env_.options->ingest.write_incomplete;
  sink.writable = p != nullptr;  // process 0 whose outputs could not be opened (broken_)
  env_.job->attach(run_id_, std::move(sink));
}

void RunSession::on_job_event(const cluster::JobEvent& e) {
  using T = cluster::JobEvent::Type;
  if (e.type == T::Expect) return ingest_.expect(e.frame);
  if (e.type != T::RunStart || pipeline_) return;
  // A process other than 0: process 0 chose the directory; this process writes its part of each frame there.
  ranks_ = e.ranks;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    dir_ = e.dir;
  }
  wire::Header h;
  if (!h.ParseFromString(e.config)) {
    spdlog::error("run {}: the configuration from server process 0 does not parse", hex(run_id_));
    return;
  }
  ingest_.adopt_config(h, e.ranks);  // sets job_run_ (configured)
  PipelineOptions po;
  po.out = e.dir;
  po.max_frames = env_.options->writer_queue;
  po.max_bytes = env_.options->writer_queue_bytes;
  po.write = env_.options->write;
  po.run_id = run_id_;
  po.cluster = true;
  po.process = env_.job->process();
  auto pipeline = std::make_unique<FramePipeline>(po, nullptr,
                                                  env_.options->stages ? env_.options->stages() : default_stages());
  {
    std::lock_guard<std::mutex> lock(mutex_);
    pipeline_ = std::move(pipeline);
  }
  attach_to_job();
}

RunSession::~RunSession() {
  close(true);
}

void RunSession::handle(const wire::Header& h, std::vector<zmq::message_t>& parts) {
  last_rejected_ = false;
  last_message_ = std::chrono::steady_clock::now();
  const bool hello = h.has_hello();
  ingest_.handle(h, parts);
  if (hello && !last_rejected_ && ranks_ == 0) ranks_ = h.hello().size();
}

std::size_t RunSession::not_written() const {
  return ingest_.pending() + ingest_.waiting();
}

void RunSession::deliver(std::shared_ptr<const RunConfig> run, CompleteFrame f) {
  if (env_.job) {
    if (f.ranks == 0) f.ranks = static_cast<int>(ranks_);
    const std::uint64_t frame = f.frame;
    const std::int64_t step = f.step;
    const bool complete = f.complete;
    const int heard = f.ranks_heard;
    env_.job->report(run_id_, frame, step, cluster::Part::Written, complete, heard, std::move(f));
    return;
  }
  ensure_outputs(*run);
  if (broken_) {
    ++lost_;
    return;
  }
  // A frame that completed in the usual way holds every rank; ingest may not have said so.
  if (f.ranks == 0) f.ranks = f.ranks_heard = static_cast<int>(ranks_);
  pipeline_->enqueue(std::move(run), std::move(f));
}

void RunSession::ensure_outputs(const RunConfig& run) {
  if (pipeline_ || broken_) return;
  try {
    open_outputs(run);
  } catch (const std::exception& e) {
    broken_ = true;
    spdlog::error("run {}: its frames cannot be written: {}", hex(run_id_), e.what());
  }
}

void RunSession::open_outputs(const RunConfig& run) {
  const ServeOptions& o = *env_.options;
  const RunDir d = env_.claim_dir(run_id_, run);
  if (!d.note.empty()) spdlog::warn("run {}: {}", hex(run_id_), d.note);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    dir_ = d.path;
  }
  std::error_code ec;
  fs::create_directories(fs::path(d.path) / "png", ec);
  if (ec) throw std::runtime_error("cannot create " + d.path + ": " + ec.message());
  std::unique_ptr<RenderPool> pool;
  std::unique_ptr<PreviewLane> preview;
  if (o.render_queue.backend != RenderBackend::None) {
    const RenderQueueOptions& q = o.render_queue;
    pool = std::make_unique<RenderPool>(d.path, q);
    const std::string where = fs::path(d.path) == fs::path(o.out) ? "" : d.path + "/";
    pool->on_done([where](const RenderJob& j, const std::string& err) {
      if (err.empty())
        spdlog::info("rendered {}{}", where, png_path(j.camera, j.frame));
      else
        spdlog::error("render of {}camera {} frame {} failed: {} (log: {}{})", where, j.camera, j.frame, err,
                      where, log_path(j.camera, j.frame));
    });
    pool->on_retry([where, retries = q.retries](const RenderJob& j, const std::string& err) {
      spdlog::warn("render of {}camera {} frame {} failed (attempt {} of {}), queued again: {}", where,
                   j.camera, j.frame, j.attempt, retries + 1, err);
    });
  }
  if (!o.preview.dir.empty()) {
    const fs::path rel = fs::path(d.path).lexically_relative(fs::path(o.out).lexically_normal());
    if (rel.empty() || rel == ".") preview = env_.take_root_preview ? env_.take_root_preview() : nullptr;
    if (!preview) {
      PreviewOptions po = o.preview;
      if (!(rel.empty() || rel == ".")) po.dir = (fs::path(o.preview.dir) / rel).string();
      try {
        preview = std::make_unique<PreviewLane>(d.path, po);
      } catch (const std::exception& e) {
        spdlog::error("run {}: no preview: {}", hex(run_id_), e.what());
      }
    }
    if (preview) spdlog::info("run {}: preview in {}/index.html", hex(run_id_), preview->dir());
  }
  PipelineOptions po;
  if (preview) po.on_commit = [this](const RunConfig& r, const WrittenFrame& w) { offer_preview(r, w); };
  po.out = d.path;
  po.writers = o.writers;
  po.max_frames = o.writer_queue;
  po.max_bytes = o.writer_queue_bytes;
  po.write = o.write;
  po.run_id = run_id_;
  po.resume = d.resume;
  resume_ = d.resume;
  if (env_.job) {
    po.cluster = true;
    po.process = env_.job->process();
  }
  auto pipeline = std::make_unique<FramePipeline>(po, pool.get(), o.stages ? o.stages() : default_stages());
  if (d.resume) {
    if (pipeline->resumed_frames() > 0)
      spdlog::info("run {} resumed in {}: {} frames already there (last frame {})", hex(run_id_), d.path,
                   pipeline->resumed_frames(), pipeline->resumed_last());
    else
      spdlog::info("run {} resumed in {}: 0 frames already there", hex(run_id_), d.path);
  } else {
    spdlog::info("run {} writes to {}", hex(run_id_), d.path);
  }
  std::lock_guard<std::mutex> lock(mutex_);
  pool_ = std::move(pool);
  preview_ = std::move(preview);
  pipeline_ = std::move(pipeline);
}

// The commit hook: the frame's preview, of the camera asked for (or the run's lowest one).
void RunSession::offer_preview(const RunConfig& run, const WrittenFrame& w) {
  const auto& cams = run.povray.cameras;
  if (cams.empty()) return;
  int cam = cams.front().id;
  for (const auto& c : cams) cam = std::min(cam, c.id);
  const int want = env_.options->preview.camera;
  if (want >= 0) {
    bool found = false;
    for (const auto& c : cams) found = found || c.id == want;
    if (found)
      cam = want;
    else if (!preview_camera_warned_.exchange(true))
      spdlog::warn("preview: the run has no camera {}; previews show camera {}", want, cam);
  }
  preview_->offer({w.frame, w.step, cam, std::chrono::system_clock::now()});
}

void RunSession::cancel_renders() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (pool_) pool_->cancel();
  if (preview_) preview_->cancel();
}

void RunSession::close(bool interrupted) {
  FramePipeline* pipeline;
  PreviewLane* preview;
  RenderPool* pool;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;
    closed_ = true;
    pipeline = pipeline_.get();
    preview = preview_.get();
    pool = pool_.get();
  }
  if (env_.job) {
    // A K-process job: every process's pipeline writes the same frames, so it closes only once the job
    // has handed it every frame decided.
    while (!env_.job->settled(run_id_)) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  if (pipeline) pipeline->close();
  if (env_.job) env_.job->detach(run_id_);
  if (preview) preview->close();  // the newest frame's preview, if one is waiting
  if (pool) {
    if (!interrupted) pool->drain();
    const std::uint64_t left = pool->cancelled();
    std::lock_guard<std::mutex> lock(mutex_);
    not_rendered_ = left;
  }
}

RunSessionCounters RunSession::counters() const {
  RunSessionCounters c;
  c.frames_discarded = ingest_.frames_discarded();
  std::lock_guard<std::mutex> lock(mutex_);
  c.frames_discarded += lost_.load();
  if (pipeline_) {
    c.frames_written = pipeline_->written();
    c.frames_discarded += pipeline_->failed();
    c.frames_repeated = pipeline_->repeated();
  }
  if (pool_) {
    c.renders_ok = pool_->rendered();
    c.renders_failed = pool_->failed();
  }
  c.renders_not_done = not_rendered_;
  if (preview_) {
    c.previews_ok = preview_->rendered();
    c.previews_skipped = preview_->skipped();
    c.previews_failed = preview_->failed();
  }
  return c;
}

std::string RunSession::dir() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return dir_;
}

}  // namespace povstream::server
