#pragma once
// The DensField stage: a frame's DensField payloads to df3 volumes (layout seamless: one stitched volume
// per DensField; layout patches: one per rank and patch, as the report) and, in layout patches, the
// frame's include dat/DensField<id>_<frame>.inc (its set of patches may differ from other frames').
// With K server processes (CompleteFrame::processes()) each quantizes its share's patches: layout
// seamless writes the one df3 together (each process the rows of its patches and of the wall layers that
// repeat them, process 0 the header); layout patches writes each process's df3s, with interpolation after
// an exchange of exactly the halo cells another process holds; process 0 writes the frame's include from
// every process's list of patches.
#include <string>
#include <vector>

#include "povstream/scene/scene_writer.hpp"
#include "povstream/server/stage.hpp"

namespace povstream::server::stages {

class DensFieldStage : public Stage {
 public:
  PayloadKind kind() const override { return PayloadKind::DensField; }
  std::string globals_section(const RunConfig& run) const override;
  std::vector<SceneFile> static_files(const RunConfig& run) const override;
  void write(const RunConfig& run, const CompleteFrame& frame, const std::string& out_dir,
             WrittenFrame& out) const override;
};

// The DensField payloads of a frame that fit the configuration; the others are described in `problems`.
std::vector<const Payload*> valid_densfield_payloads(const RunConfig& run, const CompleteFrame& frame,
                                                     std::vector<std::string>* problems);
// Where those payloads lie, by DensField and rank, in patch order (what the frame's includes reference):
// each payload's part of its DensField box (without the halo cells shipped for interpolation).
scene::PatchMap patch_map(const RunConfig& run, const std::vector<const Payload*>& payloads);

}  // namespace povstream::server::stages
