// The registration list of stages: every kind's stage, in the order they write a frame and their sections
// appear in Globals.inc. A new kind adds its stage here (and its wire entry to kinds.cpp); the frame writer
// and the pipeline name no kind.
#include "povstream/server/stages/cellfield_stage.hpp"
#include "povstream/server/stages/densfield_stage.hpp"
#include "povstream/server/stages/objects_stage.hpp"
#include "povstream/server/stages/surface_stage.hpp"
#include "povstream/server/stages/vectorfield_stage.hpp"

namespace povstream::server {

std::vector<std::unique_ptr<Stage>> default_stages() {
  std::vector<std::unique_ptr<Stage>> s;
  s.push_back(std::make_unique<stages::DensFieldStage>());
  s.push_back(std::make_unique<stages::CellFieldStage>());
  s.push_back(std::make_unique<stages::ObjectsStage>());
  s.push_back(std::make_unique<stages::SurfaceStage>());
  s.push_back(std::make_unique<stages::VectorFieldStage>());
  return s;
}

}  // namespace povstream::server
