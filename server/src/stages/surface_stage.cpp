#include "povstream/server/stages/surface_stage.hpp"

#include <cmath>
#include <map>
#include <stdexcept>
#include <tuple>

#include "povstream.pb.h"
#include "povstream/mesh/simplify.hpp"
#include "povstream/scene/atomic_file.hpp"
#include "povstream/scene/freesurface.hpp"
#include "povstream/wire/cell_mask.hpp"

namespace povstream::server::stages {
namespace {

// One rank's block: its parts (nullptr: not sent).
struct Block {
  int rank = 0, patch = 0;
  const Payload* part[5] = {nullptr, nullptr, nullptr, nullptr, nullptr};
};

std::string block_name(const Block& b) {
  return "rank " + std::to_string(b.rank) + " surface block " + std::to_string(b.patch);
}

bool decode(const Payload& p, std::vector<std::uint8_t>& mask, std::size_t& count, std::string* why) {
  mask.assign(static_cast<std::size_t>(p.box.cells()), 0);
  try {
    wire::decode_cell_mask(static_cast<wire::Encoding>(p.encoding),
                           static_cast<const std::uint8_t*>(p.data()), p.bytes(), mask.size(), mask.data());
  } catch (const std::invalid_argument& e) {
    *why = e.what();
    return false;
  }
  count = 0;
  for (std::uint8_t m : mask) count += m;
  return true;
}

// Checks a block's parts against each other and the domain; "" or why it cannot be used.
std::string check(const RunConfig& run, const Block& b, bool want_f64) {
  for (int s : {wire::SURFACE_PART_LIQUID, wire::SURFACE_PART_BAND, wire::SURFACE_PART_VALUES})
    if (!b.part[s]) return "has no " + wire::SurfacePart_Name(s) + " part";
  const Payload& liquid = *b.part[wire::SURFACE_PART_LIQUID];
  config::CellBox domain;
  domain.hi = run.domain.cells;
  if (!domain.contains(liquid.box)) return "lies outside the domain: " + liquid.box.str();
  if (!(b.part[wire::SURFACE_PART_BAND]->box == liquid.box)) return "has a band over another box";
  const Payload& v = *b.part[wire::SURFACE_PART_VALUES];
  if (v.gridded || v.components != 1 || (v.type != ValueType::Float32 && v.type != ValueType::Float64))
    return std::string("has values of ") + value_type_name(v.type) + " (fill levels are float32 or float64)";
  if ((v.type == ValueType::Float64) != want_f64)
    return "mixes float32 and float64 with the frame's other blocks";
  const bool nb = b.part[wire::SURFACE_PART_NORMAL_BAND], nv = b.part[wire::SURFACE_PART_NORMALS];
  if (nb != nv) return "has half of its normals (NORMAL_BAND and NORMALS go together)";
  if (nb) {
    const Payload& n = *b.part[wire::SURFACE_PART_NORMALS];
    if (!(b.part[wire::SURFACE_PART_NORMAL_BAND]->box == liquid.box)) return "has normals over another box";
    if (n.gridded || n.components != 3 || n.type != ValueType::Float32)
      return "has normals that are not 3 x float32 records";
  }
  return "";
}

template <class T>
void place(const Block& b, const std::vector<std::uint8_t>& liquid, const std::vector<std::uint8_t>& band,
           const std::array<int, 3>& dims, T* out) {
  const config::CellBox& box = b.part[wire::SURFACE_PART_LIQUID]->box;
  const T* v = static_cast<const T*>(b.part[wire::SURFACE_PART_VALUES]->data());
  std::size_t i = 0;
  for (int z = box.lo[2]; z <= box.hi[2]; ++z)
    for (int y = box.lo[1]; y <= box.hi[1]; ++y) {
      T* row = out + ((std::size_t(z - 1) * dims[1] + (y - 1)) * dims[0] + (box.lo[0] - 1));
      for (int x = 0; x <= box.hi[0] - box.lo[0]; ++x, ++i) row[x] = band[i] ? *v++ : liquid[i] ? T(1) : T(0);
    }
}

// Returns how many of the block's normals were not finite: they are written as (0, 0, 0), which the
// mesher treats as no normal (the vertex gets its triangles' average).
std::uint64_t place_normals(const Block& b, const std::vector<std::uint8_t>& marked,
                            const std::array<int, 3>& dims, float* out) {
  std::uint64_t bad = 0;
  const config::CellBox& box = b.part[wire::SURFACE_PART_LIQUID]->box;
  const float* n = static_cast<const float*>(b.part[wire::SURFACE_PART_NORMALS]->data());
  std::size_t i = 0;
  for (int z = box.lo[2]; z <= box.hi[2]; ++z)
    for (int y = box.lo[1]; y <= box.hi[1]; ++y) {
      float* row = out + 3 * ((std::size_t(z - 1) * dims[1] + (y - 1)) * dims[0] + (box.lo[0] - 1));
      for (int x = 0; x <= box.hi[0] - box.lo[0]; ++x, ++i)
        if (marked[i]) {
          if (std::isfinite(n[0]) && std::isfinite(n[1]) && std::isfinite(n[2])) {
            row[3 * x] = n[0], row[3 * x + 1] = n[1], row[3 * x + 2] = n[2];
          } else {
            row[3 * x] = row[3 * x + 1] = row[3 * x + 2] = 0.f;
            ++bad;
          }
          n += 3;
        }
    }
  return bad;
}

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
  std::map<std::pair<int, int>, Block> blocks;  // (rank, patch): the same order whatever came first
  for (const Payload& p : frame.of(PayloadKind::Surface)) {
    Block& b = blocks[{p.rank, p.patch}];
    b.rank = p.rank;
    b.patch = p.patch;
    if (p.sub < 0 || p.sub > wire::SURFACE_PART_NORMALS || b.part[p.sub]) {
      problems.push_back(block_name(b) + ": part " + std::to_string(p.sub) + " twice or unknown: skipped");
      continue;
    }
    b.part[p.sub] = &p;
  }
  vol.f64 = false;
  for (auto& [key, b] : blocks)
    if (b.part[wire::SURFACE_PART_VALUES]) {
      vol.f64 = b.part[wire::SURFACE_PART_VALUES]->type == ValueType::Float64;
      break;
    }
  std::vector<const Block*> usable;
  bool all_normals = true;
  for (auto& [key, b] : blocks) {
    const std::string why = check(run, b, vol.f64);
    if (!why.empty()) {
      problems.push_back(block_name(b) + " " + why + ": skipped");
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
  std::vector<std::uint8_t> liquid, band, marked;
  for (const Block* b : usable) {
    std::size_t n_liquid = 0, n_band = 0, n_marked = 0;
    std::string why;
    if (!decode(*b->part[wire::SURFACE_PART_LIQUID], liquid, n_liquid, &why) ||
        !decode(*b->part[wire::SURFACE_PART_BAND], band, n_band, &why)) {
      problems.push_back(block_name(*b) + ": " + why + ": skipped");
      continue;
    }
    if (b->part[wire::SURFACE_PART_VALUES]->records != n_band) {
      problems.push_back(block_name(*b) + ": " + std::to_string(b->part[wire::SURFACE_PART_VALUES]->records) +
                         " band values for a band of " + std::to_string(n_band) + " cells: skipped");
      continue;
    }
    const bool with_normals = !vol.normals.empty();
    if (with_normals && (!decode(*b->part[wire::SURFACE_PART_NORMAL_BAND], marked, n_marked, &why) ||
                         b->part[wire::SURFACE_PART_NORMALS]->records != n_marked)) {
      problems.push_back(block_name(*b) + ": normals that do not match their band" +
                         (why.empty() ? "" : " (" + why + ")") + ": skipped");
      continue;
    }
    if (vol.f64)
      place(*b, liquid, band, vol.dims, vol.f64_values.data());
    else
      place(*b, liquid, band, vol.dims, vol.f32_values.data());
    if (with_normals) vol.non_finite_normals += place_normals(*b, marked, vol.dims, vol.normals.data());
    ++vol.blocks;
    vol.cells_covered += static_cast<std::uint64_t>(b->part[wire::SURFACE_PART_LIQUID]->box.cells());
  }
  if (vol.cells_covered != cells)
    problems.push_back("the frame's surface blocks cover " + std::to_string(vol.cells_covered) +
                       " cells of the " + std::to_string(cells) + " in the domain (the others count as gas)");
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
  const auto& payloads = frame.of(PayloadKind::Surface);
  if (!run.povray.freesurface) {
    if (!payloads.empty())
      w.problems.push_back(std::to_string(payloads.size()) +
                           " surface payloads, but the configuration has no freesurface block: ignored");
    return;
  }
  const config::FreeSurfaceSpec& fs = *run.povray.freesurface;
  if (payloads.empty()) w.problems.push_back("no fill levels in this frame: the free surface is empty");
  const FillVolume vol = rebuild_fill_levels(run, frame, w.problems);
  mesh::Mesh m = mesh_fill_levels(vol, fs.iso());
  if (!fs.glyphs() && fs.simplify > 0) {
    mesh::SimplifyOptions so;
    so.max_distance = fs.simplify;
    m = mesh::simplify(m, so);
  }
  if (m.non_finite_samples)
    w.problems.push_back(std::to_string(m.non_finite_samples) + " fill levels were NaN or infinite (gas)");
  if (vol.non_finite_normals)
    w.problems.push_back(std::to_string(vol.non_finite_normals) +
                         " normals were NaN or infinite (their vertices get their triangles' average)");
  const std::string text = fs.glyphs()
                               ? scene::freesurface_glyphs_inc(frame.frame, fs.iso(), m.vertices, m.normals)
                               : scene::freesurface_mesh_inc(frame.frame, fs.iso(), m.triangles.size(),
                                                             m.vertices.size(),
                                                             mesh::mesh2_sdl(m, {}, fs.digits.value_or(mesh::kDefaultDigits)));
  write_text(out_dir, scene::freesurface_frame_path(frame.frame), text, w);
}

}  // namespace povstream::server::stages
