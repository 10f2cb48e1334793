#pragma once
// One kind of data's part of writing a frame (stages/: DensField, CellField, Objects, Surface, VectorField).
// A frame is written by every stage in order; each writes its own per-frame files and contributes its
// own section of Globals.inc. docs/ARCHITECTURE.md ("How to add a kind of data") says how to add one.
#include <any>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "povstream/server/frame.hpp"
#include "povstream/server/run.hpp"

namespace povstream::server {

// A text file of the scene, relative to the output directory.
struct SceneFile {
  std::string path;
  std::string text;
};

// What writing a frame produced, every stage together.
struct WrittenFrame {
  std::uint64_t frame = 0;
  std::int64_t step = 0;
  int ranks = 0, ranks_heard = 0;  // as in its CompleteFrame
  bool complete = true;
  std::vector<std::string> files;  // data files written, relative to the output directory
  // The CRC-32 of those of them written by several server processes together (each read back a part), so
  // that the pipeline need not read them back whole; the others it reads.
  std::map<std::string, std::uint32_t> checksums;
  std::uint64_t bytes = 0;
  std::vector<SceneFile> scene_files;  // the frame's scene files, written when the frame is committed
  std::vector<std::string> problems;   // invalid payloads skipped, cells not covered, NaNs
  // What a stage's write() leaves for its ordered commit() step, by kind: a value of the stage's own type,
  // which its commit() takes back with std::any_cast (checked: another type reads as nothing).
  std::map<PayloadKind, std::any> ordered;
};

class Stage {
 public:
  virtual ~Stage() = default;
  virtual PayloadKind kind() const = 0;
  // This kind's section of Globals.inc ("" for none). Static over a run: anything that can change
  // between frames goes into the frame's scene files, which the section selects by `timestep`.
  virtual std::string globals_section(const RunConfig& run) const = 0;
  // This kind's scene files that are static over a run (written once per run, before Globals.inc).
  virtual std::vector<SceneFile> static_files(const RunConfig& run) const = 0;
  // Writes the frame's data files of this kind under out_dir (each atomically) and appends to
  // out.scene_files the frame's scene files (written later, in frame order: they make the frame visible
  // to POV-Ray). Runs on any writer thread, several frames at once: it must not change state shared
  // between frames. Invalid payloads are skipped and described in out.problems. Throws
  // std::runtime_error (naming the file) on I/O failure.
  virtual void write(const RunConfig& run, const CompleteFrame& frame, const std::string& out_dir,
                     WrittenFrame& out) const = 0;
  // The ordered step: called for every written frame in frame order (the order frames completed), one
  // frame at a time, after its write() and before its scene files are written. State that spans frames
  // (the Objects stage's tracks and the run's largest force) lives here, so it does not depend on which
  // writer thread wrote which frame. It may append to out.scene_files and out.problems. Default: nothing.
  virtual void commit(const RunConfig& run, WrittenFrame& out) {
    (void)run;
    (void)out;
  }
};

// The stages of every kind the server knows, in the order they write a frame and appear in Globals.inc.
std::vector<std::unique_ptr<Stage>> default_stages();

}  // namespace povstream::server
