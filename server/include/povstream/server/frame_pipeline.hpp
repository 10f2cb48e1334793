#pragma once
// Complete frames to files and renders: a bounded queue, a pool of writer threads and a reorder buffer.
//   enqueue  (ingest thread) blocks while the queue is full (frames or bytes): the socket then stops
//            being read and ZeroMQ pushes back on the ranks.
//   write    (any writer thread, several frames at once) every stage's data files of a frame; a slow
//            stage delays only its own frame while the other writers go on.
//   commit   strictly in the order frames were enqueued, one at a time, on whichever writer finished the
//            next frame: the frame's scene files, its manifest line, its render jobs.
// One pipeline writes one run's directory. A frame number already in its manifest (a restarted server
// resuming the run) or enqueued before is never written again.
// Writers are not woken per frame: waking a thread on another CPU costs the waker more than ingesting a
// frame. They poll the queue on their own timer (1 ms while frames come, backing off to 16 ms when
// idle) and are woken early only when a backlog builds up.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "povstream/server/frame.hpp"
#include "povstream/server/frame_writer.hpp"
#include "povstream/server/manifest.hpp"
#include "povstream/server/render_pool.hpp"
#include "povstream/server/run.hpp"

namespace povstream::server {

struct PipelineOptions {
  std::string out;
  int writers = 2;                               // writer threads
  std::size_t max_frames = 64;                   // frames queued or being written, at most
  std::size_t max_bytes = std::size_t(1) << 30;  // and their bytes (one frame always fits)
  bool write = true;                             // false: count frames only (benchmarks of ingest)
  std::optional<std::uint64_t> run_id;           // the run, named in the manifest's first line
  bool resume = false;  // keep the entries of the directory's manifest.tsv (a restarted server)
  // A K-process job: this process's number. Each frame is written by every process (over the frame's
  // Comm, CompleteFrame::comm), one frame at a time in the order enqueued, which is the same on every
  // process; process 0 gathers what the others wrote and commits the frame; the others commit nothing.
  int process = 0;
  bool cluster = false;
  // Called for every committed frame, before its render jobs are queued (the preview lane's hook).
  std::function<void(const RunConfig&, const WrittenFrame&)> on_commit;
};

class FramePipeline {
 public:
  // `renders` (may be null) receives a job per camera of every committed frame.
  FramePipeline(PipelineOptions o, RenderPool* renders,
                std::vector<std::unique_ptr<Stage>> stages = default_stages());
  ~FramePipeline();  // close()
  FramePipeline(const FramePipeline&) = delete;
  FramePipeline& operator=(const FramePipeline&) = delete;

  // False (and logged) if the frame's number is in the manifest or was enqueued already: not written again.
  bool enqueue(std::shared_ptr<const RunConfig> run, CompleteFrame frame);
  // Whether the frame's number is in the manifest or was enqueued (it would not be written again).
  bool taken(std::uint64_t frame) const;
  // Writes and commits every frame enqueued so far, then stops the writers. Idempotent.
  void close();

  std::uint64_t written() const { return written_.load(); }
  std::uint64_t failed() const { return failed_.load(); }      // not written: I/O errors
  std::uint64_t repeated() const { return repeated_.load(); }  // refused: the frame number was taken
  // What the manifest held when the pipeline started (resume): how many frames, and the newest.
  std::size_t resumed_frames() const { return resumed_frames_; }
  std::uint64_t resumed_last() const { return resumed_last_; }

 private:
  struct Item {
    std::uint64_t seq = 0;
    std::shared_ptr<const RunConfig> run;
    CompleteFrame frame;
    std::size_t bytes = 0;
  };
  struct Done {
    std::shared_ptr<const RunConfig> run;
    WrittenFrame w;
    std::vector<std::uint32_t> checksums;  // CRC-32 of w.files
    std::string error;                     // write failed
    bool committed_elsewhere = false;      // a K-process job's process other than 0: process 0 commits
  };
  void work();
  bool can_take() const;                                  // under mutex_
  void commit_ready(std::unique_lock<std::mutex>& lock);  // lock held on entry and exit
  void commit(Done& d);

  PipelineOptions o_;
  RenderPool* renders_;
  FrameWriter writer_;
  WriteOutage outage_;  // frames lost to a full or unwritable output: logged, not retried
  Manifest manifest_;

  mutable std::mutex mutex_;
  // work_: the one writer that polls the queue on a timer; park_: the other idle writers, woken only
  // when every awake writer is busy with a frame (so idle writers do not all wake every millisecond).
  std::condition_variable work_, park_, space_;
  std::deque<Item> queue_;
  std::size_t in_flight_ = 0, in_flight_bytes_ = 0;  // queued or being written
  std::uint64_t next_seq_ = 0, next_commit_ = 0;
  std::deque<std::optional<Done>> done_;  // done_[i]: frame seq next_commit_ + i, once written
  std::size_t window_;                    // frames taken ahead of the next commit, at most
  bool committing_ = false, closing_ = false;
  int sleeping_ = 0;      // the polling writer waits (0 or 1)
  bool polling_ = false;  // a writer has the polling role (waiting, or taking frames without writing)
  int parked_ = 0;        // writers waiting on park_
  std::vector<std::thread> threads_;
  std::atomic<std::uint64_t> written_{0}, failed_{0}, repeated_{0};
  std::set<std::uint64_t> taken_;  // frame numbers in the manifest or enqueued (under mutex_)
  std::size_t resumed_frames_ = 0;
  std::uint64_t resumed_last_ = 0;

  static constexpr std::size_t kWakeBacklog = 8;  // frames queued before a writer is woken early
  static constexpr std::chrono::milliseconds kPollBusy{1}, kPollIdle{16};
};

}  // namespace povstream::server
