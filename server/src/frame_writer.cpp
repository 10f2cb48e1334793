#include "povstream/server/frame_writer.hpp"

#include <fstream>
#include <sstream>

#include "povstream/scene/scene_writer.hpp"
#include "povstream/server/stages/cellfield_stage.hpp"
#include "povstream/server/stages/densfield_stage.hpp"
#include "povstream/server/stages/objects_stage.hpp"
#include "povstream/server/stages/surface_stage.hpp"

namespace povstream::server {
namespace {

// A restarted server resuming a run finds its static scene in place: a file with the same bytes is left
// alone (renders of earlier frames may be reading it), a missing or different one is written.
void put_static(const std::string& dir, const std::string& path, const std::string& text) {
  std::ifstream in(dir + "/" + path, std::ios::binary);
  if (in) {
    std::ostringstream have;
    have << in.rdbuf();
    if (have.str() == text) return;
  }
  scene::write_text_atomic(dir, path, text);
}

}  // namespace

std::vector<std::unique_ptr<Stage>> default_stages() {
  std::vector<std::unique_ptr<Stage>> s;
  s.push_back(std::make_unique<stages::DensFieldStage>());
  s.push_back(std::make_unique<stages::CellFieldStage>());
  s.push_back(std::make_unique<stages::ObjectsStage>());
  s.push_back(std::make_unique<stages::SurfaceStage>());
  return s;
}

FrameWriter::FrameWriter(std::string out_dir, std::vector<std::unique_ptr<Stage>> stages)
    : out_(std::move(out_dir)), stages_(std::move(stages)) {}

WrittenFrame FrameWriter::write(const RunConfig& run, const CompleteFrame& frame) const {
  WrittenFrame w;
  w.frame = frame.frame;
  w.step = frame.step;
  for (const auto& stage : stages_) stage->write(run, frame, out_, w);
  return w;
}

void FrameWriter::write_scene(const RunConfig& run) {
  const auto& cfg = run.povray;
  for (const auto& [index, content] : run.resources) put_static(out_, scene::resource_path(index), content);
  std::vector<std::string> sections;
  for (const auto& stage : stages_) {
    for (const auto& f : stage->static_files(run)) put_static(out_, f.path, f.text);
    sections.push_back(stage->globals_section(run));
  }
  for (const auto& cam : cfg.cameras)
    put_static(out_, scene::camera_path(cam.id), scene::camera_pov(cfg, cam));
  // Globals.inc last: once it names a file that is static over the run, that file exists.
  put_static(out_, scene::globals_inc_path(), scene::compose_globals_inc(cfg, sections));
  scene_written_ = true;
  scene_run_ = run.run_id;
}

void FrameWriter::commit(const RunConfig& run, WrittenFrame& w) {
  if (!scene_written_ || scene_run_ != run.run_id) write_scene(run);
  for (const auto& stage : stages_) stage->commit(run, w);
  for (const auto& f : w.scene_files) scene::write_text_atomic(out_, f.path, f.text);
}

}  // namespace povstream::server
