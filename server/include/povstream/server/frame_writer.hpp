#pragma once
// Turns a complete frame into files: df3 volumes (layout seamless or patches), then the scene files
// that reference them (Globals.inc, Cam<N>.pov, dat/.../DensField<id>.inc, res/resource<N>.inc),
// rewritten only when they change. Every file appears atomically.
#include <cstdint>
#include <string>
#include <vector>

#include "povstream/scene/df3.hpp"
#include "povstream/scene/scene_writer.hpp"
#include "povstream/server/frame.hpp"
#include "povstream/server/run.hpp"

namespace povstream::server {

struct WrittenFrame {
  std::uint64_t frame = 0;
  std::int64_t step = 0;
  std::vector<std::string> files;  // relative to the output directory
  std::uint64_t bytes = 0;
  scene::QuantizeStats stats;
  std::vector<std::string> problems;  // invalid patches skipped, cells not covered, NaNs
};

class FrameWriter {
 public:
  explicit FrameWriter(std::string out_dir) : out_(std::move(out_dir)) {}
  // Throws std::runtime_error on I/O failure (naming the file).
  WrittenFrame write(const RunConfig& run, const CompleteFrame& frame);
  // The scene files alone (also written before the first frame so a user can look at them).
  void write_scene(const RunConfig& run, const scene::PatchMap& patches);

 private:
  std::string out_;
  std::uint64_t scene_run_ = 0;
  scene::PatchMap scene_patches_;
  bool scene_written_ = false;
};

// The patches of a frame that fit the configuration; the others are reported in `problems`, not kept.
std::vector<const PatchData*> valid_patches(const RunConfig& run, const CompleteFrame& frame,
                                            std::vector<std::string>* problems);
// Where those patches lie, by DensField and rank, in patch order (what the scene files reference).
scene::PatchMap patch_map(const std::vector<const PatchData*>& patches);

}  // namespace povstream::server
