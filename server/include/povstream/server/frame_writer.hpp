#pragma once
// Turns a complete frame into files, one stage per kind of data (stage.hpp), in two steps:
//   write   the frame's data files (df3 volumes, ...): any writer thread, several frames at once;
//   commit  in frame order, one frame at a time: the run's static scene files the first time (resources,
//           Cam<N>.pov, the stages' static files, Globals.inc last), then the frame's scene files that
//           Globals.inc selects by timestep. Once those exist, POV-Ray can render the frame.
// Every file appears atomically.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "povstream/server/frame.hpp"
#include "povstream/server/run.hpp"
#include "povstream/server/stage.hpp"

namespace povstream::server {

class FrameWriter {
 public:
  explicit FrameWriter(std::string out_dir, std::vector<std::unique_ptr<Stage>> stages = default_stages());
  // Every stage's data files of the frame. Thread-safe. Throws std::runtime_error on I/O failure.
  WrittenFrame write(const RunConfig& run, const CompleteFrame& frame) const;
  // Makes a written frame visible (one caller at a time, frames in order). Throws on I/O failure.
  // Runs every stage's ordered commit step on it first.
  void commit(const RunConfig& run, WrittenFrame& frame);
  // The run's static scene files (also what commit writes before a run's first frame).
  void write_scene(const RunConfig& run);
  // Removes what a frame that could not be committed left (its data and scene files): a frame is on
  // disk whole or not at all, and a full disk gets that space back. Never throws.
  void discard(const WrittenFrame& frame) const;

 private:
  std::string out_;
  std::vector<std::unique_ptr<Stage>> stages_;
  bool scene_written_ = false;
  std::uint64_t scene_run_ = 0;
};

// Frames that cannot be written (disk full, output unwritable) are lost, not retried: the stream goes
// on and writing resumes by itself with the first frame that can be written. This says so clearly
// without a line per frame through a long outage: the first kDetailed losses of an outage each with
// their error (the file and the errno text), then a summary at 10, 100, 1000, ... frames lost or after
// kSummaryEvery without a line; and "writing resumed" when a frame is written again. One caller at a
// time (the pipeline's commit step); the counters may be read from any thread.
class WriteOutage {
 public:
  static constexpr std::uint64_t kDetailed = 3;
  static constexpr std::chrono::seconds kSummaryEvery{60};

  explicit WriteOutage(std::string out_dir);
  void lost(std::uint64_t frame, const std::string& error);
  void written(std::uint64_t frame);
  // At the end of the stream: a last summary if the output was still not writable.
  void finish();

  std::uint64_t lost_total() const { return total_.load(); }  // over every outage
  std::uint64_t outages() const { return outages_.load(); }
  bool ongoing() const { return lost_now_ > 0; }

 private:
  using Clock = std::chrono::steady_clock;
  std::string out_;
  std::uint64_t lost_now_ = 0, first_ = 0, last_ = 0, next_summary_ = 10;
  std::string first_error_, last_error_;
  Clock::time_point started_{}, logged_{};
  std::atomic<std::uint64_t> total_{0}, outages_{0};
};

}  // namespace povstream::server
