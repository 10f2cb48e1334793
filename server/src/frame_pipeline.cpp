#include "povstream/server/frame_pipeline.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "cluster/written.hpp"
#include "povstream/server/cluster/comm.hpp"

namespace povstream::server {

FramePipeline::FramePipeline(PipelineOptions o, RenderPool* renders,
                             std::vector<std::unique_ptr<Stage>> stages)
    : o_(std::move(o)),
      renders_(renders),
      writer_(o_.out, std::move(stages)),
      outage_(o_.out),
      manifest_(o_.out, o_.run_id),
      window_(std::max<std::size_t>(o_.max_frames, static_cast<std::size_t>(std::max(o_.writers, 1)))) {
  if (o_.resume) {
    for (const auto& [frame, e] : manifest_.resume()) taken_.insert(frame);
    resumed_frames_ = taken_.size();
    resumed_last_ = taken_.empty() ? 0 : *taken_.rbegin();
  }
  // A K-process job writes one frame at a time: the frames' collectives meet in the order enqueued.
  const int n = o_.cluster ? 1 : std::max(o_.writers, 1);
  for (int i = 0; i < n; ++i) threads_.emplace_back([this] { work(); });
}

FramePipeline::~FramePipeline() {
  close();
}

bool FramePipeline::enqueue(std::shared_ptr<const RunConfig> run, CompleteFrame frame) {
  const std::size_t bytes = frame.bytes();
  std::unique_lock<std::mutex> lock(mutex_);
  if (!taken_.insert(frame.frame).second) {
    // A completed frame is never overwritten: its files and manifest line stay as they are.
    ++repeated_;
    spdlog::warn("frame {} (step {}) is already in {}/manifest.tsv: not written again", frame.frame,
                 frame.step, o_.out);
    return false;
  }
  space_.wait(lock, [&] {
    return in_flight_ == 0 || (in_flight_ < o_.max_frames && in_flight_bytes_ + bytes <= o_.max_bytes);
  });
  queue_.push_back(Item{next_seq_++, std::move(run), std::move(frame), bytes});
  ++in_flight_;
  in_flight_bytes_ += bytes;
  if (!polling_) {
    if (parked_ > 0) park_.notify_one();  // every awake writer is busy: one of the parked takes this frame
  } else if (sleeping_ > 0 && (queue_.size() >= kWakeBacklog || in_flight_bytes_ >= o_.max_bytes / 2)) {
    work_.notify_one();
  }
  return true;
}

bool FramePipeline::taken(std::uint64_t frame) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return taken_.count(frame) > 0;
}

bool FramePipeline::can_take() const {
  // The window bounds the reorder buffer: a slow frame holds back the commits of the frames after it.
  return !queue_.empty() && queue_.front().seq < next_commit_ + window_;
}

void FramePipeline::work() {
  std::chrono::milliseconds poll = kPollBusy;
  bool poller = false;  // this writer has the polling role
  for (;;) {
    Item item;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      const auto ready = [&] { return can_take() || (closing_ && queue_.empty()); };
      if (!poller && !polling_) polling_ = poller = true;
      if (poller) {
        ++sleeping_;
        // Busy: poll every 1 ms; idle: back off to 16 ms (a frame after a pause is written at most 16 ms
        // late; an idle server's polling writer wakes ~60 times a second).
        if (!work_.wait_for(lock, poll, ready)) poll = std::min(2 * poll, kPollIdle);
        --sleeping_;
      } else {
        ++parked_;
        park_.wait(lock, [&] { return ready() || !polling_; });
        --parked_;
        if (!can_take() && !(closing_ && queue_.empty())) continue;  // to take over the polling
      }
      if (!can_take()) {
        if (closing_ && queue_.empty()) {
          if (poller) {
            polling_ = false;
            park_.notify_all();  // the parked writers stop too
          }
          return;
        }
        continue;
      }
      poll = kPollBusy;
      item = std::move(queue_.front());
      queue_.pop_front();
      if (o_.write && poller) {
        // Busy with this frame: another writer polls meanwhile, and takes the next frame now if there is one.
        polling_ = poller = false;
        if (parked_ > 0) park_.notify_one();
      }
      if (!o_.write) {
        // Gather only (benchmarks of ingest): nothing to write or commit, one lock per frame as ingest's.
        --in_flight_;
        in_flight_bytes_ -= item.bytes;
        ++next_commit_;
        ++written_;
      }
    }
    if (!o_.write) {
      space_.notify_one();
      continue;
    }
    Done d;
    d.run = item.run;
    try {
      d.w = writer_.write(*item.run, item.frame);
      // Read back here, on the writer thread in parallel with other frames, not in the serial commit.
      for (const auto& f : d.w.files) {
        const auto known = d.w.checksums.find(f);
        d.checksums.push_back(known != d.w.checksums.end() ? known->second : file_crc32(o_.out + "/" + f));
      }
    } catch (const std::exception& e) {
      d.error = e.what();
    }
    if (o_.cluster) {
      // Every process's part is written: process 0 gathers them and commits; a failure anywhere loses the
      // frame everywhere.
      cluster::Comm& c = item.frame.processes();
      const bool ok = c.all(d.error.empty());
      try {
        cluster::gather_written(c, d.w, d.checksums, d.error);
      } catch (const std::exception& e) {
        if (d.error.empty()) d.error = e.what();
      }
      if (!ok) {
        if (d.error.empty()) d.error = "another server process could not write its part";
        writer_.discard(d.w);
      }
      d.committed_elsewhere = o_.process != 0;
    }
    d.w.frame = item.frame.frame;
    d.w.step = item.frame.step;
    d.w.ranks = item.frame.ranks;
    d.w.ranks_heard = item.frame.ranks_heard;
    d.w.complete = item.frame.complete;
    item.frame = CompleteFrame{};  // the payloads go back to ZeroMQ before the next frame is taken
    {
      std::unique_lock<std::mutex> lock(mutex_);
      --in_flight_;
      in_flight_bytes_ -= item.bytes;
      const std::size_t at = static_cast<std::size_t>(item.seq - next_commit_);
      if (done_.size() <= at) done_.resize(at + 1);
      done_[at] = std::move(d);
      space_.notify_one();
      commit_ready(lock);
    }
  }
}

void FramePipeline::commit_ready(std::unique_lock<std::mutex>& lock) {
  if (committing_) return;  // the committing writer will find this frame too
  committing_ = true;
  while (!done_.empty() && done_.front()) {
    Done d = std::move(*done_.front());
    done_.pop_front();
    ++next_commit_;
    lock.unlock();
    commit(d);
    lock.lock();
  }
  committing_ = false;
}

void FramePipeline::commit(Done& d) {
  WrittenFrame& w = d.w;
  if (d.committed_elsewhere) {
    if (d.error.empty()) ++written_;
    return;
  }
  // A frame that cannot be written (disk full, output unwritable) is lost: counted, logged without a
  // line per frame, its files removed; the next frame tries again (the static scene too, if it failed).
  if (!d.error.empty()) {
    ++failed_;
    outage_.lost(w.frame, d.error);
    return;
  }
  try {
    writer_.commit(*d.run, w);
  } catch (const std::exception& e) {
    ++failed_;
    writer_.discard(w);
    outage_.lost(w.frame, e.what());
    return;
  }
  try {
    ManifestEntry e;
    e.frame = w.frame;
    e.step = w.step;
    e.bytes = w.bytes;
    e.ranks = w.ranks;
    e.ranks_heard = w.ranks_heard;
    e.complete = w.complete;
    e.paths = w.files;
    e.checksums = d.checksums;
    for (const auto& f : w.scene_files) {
      e.paths.push_back(f.path);
      e.checksums.push_back(text_crc32(f.text));
    }
    e.files = e.paths.size();
    manifest_.add(e);
  } catch (const std::exception& e) {
    ++failed_;  // its files are whole: the manifest's next rewrite lists it
    outage_.lost(w.frame, e.what());
    return;
  }
  outage_.written(w.frame);
  for (const auto& p : w.problems) spdlog::warn("frame {}: {}", w.frame, p);
  spdlog::info("frame {} (step {}) written: {} file(s), {:.2f} MB", w.frame, w.step, w.files.size(),
               w.bytes / 1e6);
  ++written_;
  if (o_.on_commit) o_.on_commit(*d.run, w);
  if (renders_)
    for (const auto& cam : d.run->povray.cameras) renders_->submit({w.frame, cam.id});
}

void FramePipeline::close() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    closing_ = true;
  }
  work_.notify_all();
  park_.notify_all();
  for (auto& t : threads_) t.join();
  threads_.clear();
  outage_.finish();
}

}  // namespace povstream::server
