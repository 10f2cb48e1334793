#include "povstream/server/frame_writer.hpp"

#include <algorithm>
#include <sstream>

namespace povstream::server {
namespace {

bool valid_patch(const RunConfig& run, const PatchData& p, std::string* why) {
  const auto& dfs = run.povray.densfields;
  if (p.densfield < 0 || p.densfield >= static_cast<int>(dfs.size())) {
    *why = "rank " + std::to_string(p.rank) + " sent DensField " + std::to_string(p.densfield) +
           ", the configuration has " + std::to_string(dfs.size());
    return false;
  }
  const auto& df = dfs[p.densfield];
  if (p.box.empty() || !df.box.contains(p.box)) {
    *why = "rank " + std::to_string(p.rank) + " sent DensField " + std::to_string(p.densfield) + " patch " +
           p.box.str() + " outside the DensField box " + df.box.str();
    return false;
  }
  const std::size_t expect = static_cast<std::size_t>(p.box.cells()) * scene::value_size(p.type);
  if (p.bulk->size() != expect) {
    *why = "rank " + std::to_string(p.rank) + " sent " + std::to_string(p.bulk->size()) +
           " bytes for patch " + p.box.str() + ", expected " + std::to_string(expect);
    return false;
  }
  return true;
}

// Quantizes a patch into its place inside a volume covering `vol` (x fastest).
scene::QuantizeStats quantize_into(const scene::Quantizer& q, const PatchData& p, const config::CellBox& vol,
                                   std::uint8_t* out) {
  const auto vs = vol.size();
  const std::size_t row = static_cast<std::size_t>(vs[0]) * q.precision(), slice = row * vs[1];
  std::uint8_t* dst = out + (p.box.lo[2] - vol.lo[2]) * slice + (p.box.lo[1] - vol.lo[1]) * row +
                      static_cast<std::size_t>(p.box.lo[0] - vol.lo[0]) * q.precision();
  return q.run_box(p.data(), p.type, p.box.size(), dst, row, slice);
}

}  // namespace

std::vector<const PatchData*> valid_patches(const RunConfig& run, const CompleteFrame& frame,
                                            std::vector<std::string>* problems) {
  std::vector<const PatchData*> valid;
  for (const auto& p : frame.patches) {
    std::string why;
    if (valid_patch(run, p, &why))
      valid.push_back(&p);
    else if (problems)
      problems->push_back(why);
  }
  return valid;
}

scene::PatchMap patch_map(const std::vector<const PatchData*>& patches) {
  scene::PatchMap map;
  for (const PatchData* p : patches) {
    auto& boxes = map[p->densfield][p->rank];
    if (static_cast<int>(boxes.size()) <= p->patch) boxes.resize(p->patch + 1);
    boxes[p->patch] = p->box;
  }
  return map;
}

void FrameWriter::write_scene(const RunConfig& run, const scene::PatchMap& patches) {
  if (scene_written_ && scene_run_ == run.run_id && scene_patches_ == patches) return;
  const auto& cfg = run.povray;
  for (const auto& [index, content] : run.resources)
    scene::write_text_atomic(out_, scene::resource_path(index), content);
  for (const auto& df : cfg.densfields) {
    if (cfg.layout == config::Layout::Seamless) {
      scene::write_text_atomic(out_, scene::densfield_inc_path_seamless(df.id),
                               scene::densfield_inc_seamless(df));
    } else if (auto it = patches.find(df.id); it != patches.end()) {
      for (const auto& [pid, boxes] : it->second)
        scene::write_text_atomic(out_, scene::densfield_inc_path_patch(df.id, pid),
                                 scene::densfield_inc_patches(df, pid, boxes));
    }
  }
  for (const auto& cam : cfg.cameras)
    scene::write_text_atomic(out_, scene::camera_path(cam.id), scene::camera_pov(cfg, cam));
  // Globals.inc last: once it names a file, that file exists.
  scene::write_text_atomic(out_, "Globals.inc", scene::globals_inc(cfg, patches));
  scene_written_ = true;
  scene_run_ = run.run_id;
  scene_patches_ = patches;
}

WrittenFrame FrameWriter::write(const RunConfig& run, const CompleteFrame& frame) {
  WrittenFrame w;
  w.frame = frame.frame;
  w.step = frame.step;
  const auto& cfg = run.povray;
  const std::vector<const PatchData*> valid = valid_patches(run, frame, &w.problems);

  for (const auto& df : cfg.densfields) {
    const scene::Quantizer q(df.range_lo, df.range_hi, df.precision);
    std::vector<const PatchData*> mine;
    for (const PatchData* p : valid)
      if (p->densfield == df.id) mine.push_back(p);
    if (cfg.layout == config::Layout::Seamless) {
      // One volume stitched from every rank: POV-Ray interpolates across what were patch borders.
      std::vector<std::uint8_t> vol(static_cast<std::size_t>(df.box.cells()) * df.precision, 0);
      std::int64_t covered = 0;
      for (const PatchData* p : mine) {
        w.stats += quantize_into(q, *p, df.box, vol.data());
        covered += p->box.cells();
      }
      if (covered != df.box.cells())
        w.problems.push_back("DensField " + std::to_string(df.id) + ": " + std::to_string(covered) + " of " +
                             std::to_string(df.box.cells()) + " cells arrived (the rest are 0)");
      const std::string rel = scene::df3_path_seamless(df.id, frame.frame);
      scene::write_df3(out_ + "/" + rel, df.box.size(), df.precision, vol.data());
      w.files.push_back(rel);
      w.bytes += vol.size() + 6;
    } else {
      for (const PatchData* p : mine) {
        std::vector<std::uint8_t> vol(static_cast<std::size_t>(p->box.cells()) * df.precision);
        w.stats += quantize_into(q, *p, p->box, vol.data());
        const std::string rel = scene::df3_path_patch(df.id, p->rank, p->patch, frame.frame);
        scene::write_df3(out_ + "/" + rel, p->box.size(), df.precision, vol.data());
        w.files.push_back(rel);
        w.bytes += vol.size() + 6;
      }
    }
  }
  if (w.stats.nan > 0) w.problems.push_back(std::to_string(w.stats.nan) + " NaN values written as 0");
  write_scene(run, patch_map(valid));
  return w;
}

}  // namespace povstream::server
