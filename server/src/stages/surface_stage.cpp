#include "povstream/server/stages/surface_stage.hpp"

#include "povstream.pb.h"
#include "povstream/mesh/simplify.hpp"
#include "povstream/scene/atomic_file.hpp"
#include "povstream/scene/freesurface.hpp"
#include "povstream/server/cluster/comm.hpp"
#include "surface_blocks.hpp"
#include "surface_slabs.hpp"

namespace povstream::server::stages {
namespace {

using surface::Block;

void write_text(const std::string& out_dir, const std::string& rel, const std::string& text,
                WrittenFrame& w) {
  scene::write_file_atomic(out_dir + "/" + rel, text.data(), text.size());
  w.files.push_back(rel);
  w.bytes += text.size();
}

}  // namespace

FillVolume rebuild_fill_levels(const RunConfig& run, const CompleteFrame& frame,
                               std::vector<std::string>& problems) {
  FillVolume vol;
  vol.dims = run.domain.cells;
  const std::size_t cells = std::size_t(vol.dims[0]) * vol.dims[1] * vol.dims[2];
  const surface::Blocks blocks = surface::group_blocks(frame, problems);
  vol.f64 = surface::first_values_f64(blocks).value_or(false);
  std::vector<const Block*> usable;
  bool all_normals = true;
  for (auto& [key, b] : blocks) {
    const std::string why = surface::check(run, b, vol.f64);
    if (!why.empty()) {
      problems.push_back(surface::block_name(b) + " " + why + ": skipped");
      continue;
    }
    usable.push_back(&b);
    all_normals = all_normals && b.part[wire::SURFACE_PART_NORMALS];
  }
  if (vol.f64)
    vol.f64_values.assign(cells, 0.0);
  else
    vol.f32_values.assign(cells, 0.f);
  if (all_normals && !usable.empty()) vol.normals.assign(3 * cells, 0.f);
  const surface::Dense domain{{1, 1, 1}, vol.dims};
  surface::Masks masks;
  for (const Block* b : usable) {
    const bool with_normals = !vol.normals.empty();
    const std::string problem = surface::decode_block(*b, with_normals, masks);
    if (!problem.empty()) {
      problems.push_back(problem);
      continue;
    }
    if (vol.f64)
      surface::place(*b, masks, domain, vol.f64_values.data());
    else
      surface::place(*b, masks, domain, vol.f32_values.data());
    if (with_normals) vol.non_finite_normals += surface::place_normals(*b, masks, domain, vol.normals.data());
    ++vol.blocks;
    vol.cells_covered += static_cast<std::uint64_t>(b->box().cells());
  }
  if (vol.cells_covered != cells) problems.push_back(surface::coverage_problem(vol.cells_covered, cells));
  return vol;
}

mesh::Mesh mesh_fill_levels(const FillVolume& v, double iso) {
  mesh::ExtractOptions o;
  o.iso = iso;
  o.threads = 1;  // the writer pool meshes several frames at once
  if (!v.normals.empty()) {
    o.normals = mesh::NormalSource::Given;
    o.given_normals = v.normals.data();
  }
  if (v.f64) {
    mesh::VolumeView<double> view;
    view.values = v.f64_values.data();
    view.dims = v.dims;
    return mesh::extract(view, o);
  }
  mesh::VolumeView<float> view;
  view.values = v.f32_values.data();
  view.dims = v.dims;
  return mesh::extract(view, o);
}

std::string SurfaceStage::globals_section(const RunConfig& run) const {
  return scene::freesurface_section(run.povray);
}

std::vector<SceneFile> SurfaceStage::static_files(const RunConfig&) const {
  return {};
}

void SurfaceStage::write(const RunConfig& run, const CompleteFrame& frame, const std::string& out_dir,
                         WrittenFrame& w) const {
  if (frame.processes().size() > 1) return surface::write_slabs(run, frame, out_dir, w);
  const auto& payloads = frame.of(PayloadKind::Surface);
  if (!run.povray.freesurface) {
    if (!payloads.empty()) w.problems.push_back(surface::ignored_problem(payloads.size()));
    return;
  }
  const config::FreeSurfaceSpec& fs = *run.povray.freesurface;
  if (payloads.empty()) w.problems.push_back(surface::kNoFillLevels);
  const FillVolume vol = rebuild_fill_levels(run, frame, w.problems);
  mesh::Mesh m = mesh_fill_levels(vol, fs.iso());
  if (!fs.glyphs() && fs.simplify > 0) {
    mesh::SimplifyOptions so;
    so.max_distance = fs.simplify;
    m = mesh::simplify(m, so);
  }
  surface::count_problems(m.non_finite_samples, vol.non_finite_normals, w.problems);
  const std::string text = fs.glyphs()
                               ? scene::freesurface_glyphs_inc(frame.frame, fs.iso(), m.vertices, m.normals)
                               : scene::freesurface_mesh_inc(frame.frame, fs.iso(), m.triangles.size(),
                                                             m.vertices.size(),
                                                             mesh::mesh2_sdl(m, {}, fs.digits.value_or(mesh::kDefaultDigits)));
  write_text(out_dir, scene::freesurface_frame_path(frame.frame), text, w);
}

}  // namespace povstream::server::stages
