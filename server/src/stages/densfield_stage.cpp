#include "povstream/server/stages/densfield_stage.hpp"

#include "povstream/scene/df3.hpp"

namespace povstream::server::stages {
namespace {

std::string from(const Payload& p) {
  return "rank " + std::to_string(p.rank) + " sent DensField " + std::to_string(p.item);
}

bool valid(const RunConfig& run, const Payload& p, std::string* why) {
  const auto& dfs = run.povray.densfields;
  if (p.item < 0 || p.item >= static_cast<int>(dfs.size())) {
    *why = from(p) + ", the configuration has " + std::to_string(dfs.size());
    return false;
  }
  if (p.type != ValueType::Float32 && p.type != ValueType::Float64) {
    *why = from(p) + " as " + value_type_name(p.type) +
           " values: a DensField is floating point (float32 or " + "float64)";
    return false;
  }
  if (!p.gridded || p.components != 1) {
    *why = from(p) +
           (p.gridded ? " with " + std::to_string(p.components) + " components per cell"
                      : std::string(" as records")) +
           ": a DensField has one value per cell of a box";
    return false;
  }
  const auto& df = dfs[p.item];
  if (p.box.empty() || !df.box.contains(p.box)) {
    *why = from(p) + " patch " + p.box.str() + " outside the DensField box " + df.box.str();
    return false;
  }
  const std::size_t expect = static_cast<std::size_t>(p.box.cells()) * value_size(p.type);
  if (p.bytes() != expect) {
    *why = from(p) + ": " + std::to_string(p.bytes()) + " bytes for patch " + p.box.str() + ", expected " +
           std::to_string(expect);
    return false;
  }
  return true;
}

scene::ValueType scene_type(ValueType t) {
  return t == ValueType::Float64 ? scene::ValueType::Float64 : scene::ValueType::Float32;
}

// Quantizes a patch into its place inside a volume covering `vol` (x fastest).
scene::QuantizeStats quantize_into(const scene::Quantizer& q, const Payload& p, const config::CellBox& vol,
                                   std::uint8_t* out) {
  const auto vs = vol.size();
  const std::size_t row = static_cast<std::size_t>(vs[0]) * q.precision(), slice = row * vs[1];
  std::uint8_t* dst = out + (p.box.lo[2] - vol.lo[2]) * slice + (p.box.lo[1] - vol.lo[1]) * row +
                      static_cast<std::size_t>(p.box.lo[0] - vol.lo[0]) * q.precision();
  return q.run_box(p.data(), scene_type(p.type), p.box.size(), dst, row, slice);
}

}  // namespace

std::vector<const Payload*> valid_densfield_payloads(const RunConfig& run, const CompleteFrame& frame,
                                                     std::vector<std::string>* problems) {
  std::vector<const Payload*> out;
  for (const auto& p : frame.of(PayloadKind::DensField)) {
    std::string why;
    if (valid(run, p, &why))
      out.push_back(&p);
    else if (problems)
      problems->push_back(why);
  }
  return out;
}

scene::PatchMap patch_map(const std::vector<const Payload*>& payloads) {
  scene::PatchMap map;
  for (const Payload* p : payloads) {
    auto& boxes = map[p->item][p->rank];
    if (static_cast<int>(boxes.size()) <= p->patch) boxes.resize(p->patch + 1);
    boxes[p->patch] = p->box;
  }
  return map;
}

std::string DensFieldStage::globals_section(const RunConfig& run) const {
  return scene::densfields_section(run.povray);
}

std::vector<SceneFile> DensFieldStage::static_files(const RunConfig& run) const {
  std::vector<SceneFile> files;
  // Seamless: one access function for every frame (the df3 it reads is selected by timestep).
  if (run.povray.layout == config::Layout::Seamless)
    for (const auto& df : run.povray.densfields)
      files.push_back({scene::densfield_inc_path_seamless(df.id), scene::densfield_inc_seamless(df)});
  return files;
}

void DensFieldStage::write(const RunConfig& run, const CompleteFrame& frame, const std::string& out_dir,
                           WrittenFrame& w) const {
  const auto& cfg = run.povray;
  const std::vector<const Payload*> valid = valid_densfield_payloads(run, frame, &w.problems);
  const scene::PatchMap map = cfg.layout == config::Layout::Patches ? patch_map(valid) : scene::PatchMap{};
  scene::QuantizeStats stats;
  for (const auto& df : cfg.densfields) {
    const scene::Quantizer q(df.range_lo, df.range_hi, df.precision);
    std::vector<const Payload*> mine;
    for (const Payload* p : valid)
      if (p->item == df.id) mine.push_back(p);
    if (cfg.layout == config::Layout::Seamless) {
      // One volume stitched from every rank: POV-Ray interpolates across what were patch borders.
      std::vector<std::uint8_t> vol(static_cast<std::size_t>(df.box.cells()) * df.precision, 0);
      std::int64_t covered = 0;
      for (const Payload* p : mine) {
        stats += quantize_into(q, *p, df.box, vol.data());
        covered += p->box.cells();
      }
      if (covered != df.box.cells())
        w.problems.push_back("DensField " + std::to_string(df.id) + ": " + std::to_string(covered) + " of " +
                             std::to_string(df.box.cells()) + " cells arrived (the rest are 0)");
      const std::string rel = scene::df3_path_seamless(df.id, frame.frame);
      scene::write_df3(out_dir + "/" + rel, df.box.size(), df.precision, vol.data());
      w.files.push_back(rel);
      w.bytes += vol.size() + 6;
    } else {
      for (const Payload* p : mine) {
        std::vector<std::uint8_t> vol(static_cast<std::size_t>(p->box.cells()) * df.precision);
        stats += quantize_into(q, *p, p->box, vol.data());
        const std::string rel = scene::df3_path_patch(df.id, p->rank, p->patch, frame.frame);
        scene::write_df3(out_dir + "/" + rel, p->box.size(), df.precision, vol.data());
        w.files.push_back(rel);
        w.bytes += vol.size() + 6;
      }
      // The frame's own include: which ranks and patches this frame has, and their sum.
      const auto it = map.find(df.id);
      w.scene_files.push_back({scene::densfield_frame_inc_path(df.id, frame.frame),
                               scene::densfield_frame_inc(
                                   df, it == map.end() ? scene::ProcessPatches{} : it->second, frame.frame)});
    }
  }
  if (stats.nan > 0) w.problems.push_back(std::to_string(stats.nan) + " NaN values written as 0");
}

}  // namespace povstream::server::stages
