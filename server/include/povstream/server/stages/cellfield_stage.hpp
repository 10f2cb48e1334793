#pragma once
// The CellField stage: a frame's selection masks (one payload per CellField, flag and rank patch) to the
// frame's include of boxes, dat/CellField<id>_<frame>.inc (layout patches: one per rank,
// dat/<pid>/CellField<id>_<frame>.inc, which the frame's include includes), and the CellField section
// of Globals.inc, which selects the frame's include by timestep. scene/cellfield.hpp builds the boxes.
// With K server processes each builds the boxes of its share's cells (layout seamless: boxes end at the
// seams between shares; the cells drawn are the same) and the frame's include is every process's part in
// process order, written together; layout patches gives the same bytes as one process.
#include <string>
#include <vector>

#include "povstream/server/stage.hpp"

namespace povstream::server::stages {

class CellFieldStage : public Stage {
 public:
  PayloadKind kind() const override { return PayloadKind::CellField; }
  std::string globals_section(const RunConfig& run) const override;
  std::vector<SceneFile> static_files(const RunConfig& run) const override;
  void write(const RunConfig& run, const CompleteFrame& frame, const std::string& out_dir,
             WrittenFrame& out) const override;
};

}  // namespace povstream::server::stages
