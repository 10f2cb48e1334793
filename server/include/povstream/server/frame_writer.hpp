#pragma once
// Turns a complete frame into files, one stage per kind of data (stage.hpp), in two steps:
//   write   the frame's data files (df3 volumes, ...): any writer thread, several frames at once;
//   commit  in frame order, one frame at a time: the run's static scene files the first time (resources,
//           Cam<N>.pov, the stages' static files, Globals.inc last), then the frame's scene files that
//           Globals.inc selects by timestep. Once those exist, POV-Ray can render the frame.
// Every file appears atomically.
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

 private:
  std::string out_;
  std::vector<std::unique_ptr<Stage>> stages_;
  bool scene_written_ = false;
  std::uint64_t scene_run_ = 0;
};

}  // namespace povstream::server
