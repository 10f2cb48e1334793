#pragma once
// The VectorField stage: a frame's VectorField payloads (every rank's samples) are put into ONE sample
// lattice per VectorField, so that glyphs and streamlines do not depend on the decomposition (a line
// crosses rank borders unbroken); streamlines are integrated here (scene/streamlines.hpp, RK4), on a
// writer thread. It writes the frame's include dat/VectorField<id>_<frame>.inc (scene/vectorfield.hpp).
// With K server processes every process's samples are gathered to process 0 (the lattice is small, by
// stride), which writes the includes as one process does.
#include <string>
#include <vector>

#include "povstream/scene/streamlines.hpp"
#include "povstream/server/stage.hpp"

namespace povstream::server::stages {

// The samples of VectorField `id` in the frame: missing samples (a rank's part lost) are 0, which reads as
// a wall; invalid payloads are skipped. Both are described in `problems`.
scene::VectorGrid assemble_vectorfield(const RunConfig& run, const CompleteFrame& frame, int id,
                                       std::vector<std::string>& problems);

class VectorFieldStage : public Stage {
 public:
  PayloadKind kind() const override { return PayloadKind::VectorField; }
  std::string globals_section(const RunConfig& run) const override;
  std::vector<SceneFile> static_files(const RunConfig&) const override { return {}; }
  void write(const RunConfig& run, const CompleteFrame& frame, const std::string& out_dir,
             WrittenFrame& out) const override;
};

}  // namespace povstream::server::stages
