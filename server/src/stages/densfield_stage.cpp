#include "povstream/server/stages/densfield_stage.hpp"

#include <cstring>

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
  if (p.box.empty() || !df.shipped.contains(p.box)) {
    *why =
        from(p) + " patch " + p.box.str() + " outside the DensField box " + df.box.str() +
        (df.halo() > 0 ? " and the " + std::to_string(df.halo()) + " layer(s) around it that interpolation " +
                             std::to_string(df.interpolation) + " reads, " + df.shipped.str()
                       : std::string());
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

// The cells of a patch's df3 in layout patches: its own part of the DensField box (a payload may carry
// only halo cells for its neighbours, and then has no df3 of its own).
config::CellBox own_box(const config::DensFieldSpec& df, const Payload& p) {
  return p.box.intersect(df.box);
}

// The DensField box grown by the interpolation's halo, filled from every rank's shipped cells; the layers
// beyond the domain's walls (outside `shipped`) repeat the boundary layer, so POV-Ray's interpolation
// clamps to the boundary cell there instead of wrapping around to the opposite face.
struct HaloVolume {
  config::CellBox box;
  std::vector<std::uint8_t> bytes;
  std::int64_t covered = 0;  // shipped cells that arrived
};

HaloVolume halo_volume(const scene::Quantizer& q, const config::DensFieldSpec& df,
                       const std::vector<const Payload*>& mine, scene::QuantizeStats& stats) {
  HaloVolume v;
  v.box = df.box.grown(df.halo());
  const auto s = v.box.size();
  const std::size_t vs = q.precision(), row = static_cast<std::size_t>(s[0]) * vs, slice = row * s[1];
  v.bytes.assign(slice * s[2], 0);
  for (const Payload* p : mine) {
    stats += quantize_into(q, *p, v.box, v.bytes.data());
    v.covered += p->box.cells();
  }
  if (df.halo() == 0) return v;
  std::uint8_t* b = v.bytes.data();
  const auto& in = df.shipped;
  // x: within every row, then y: whole rows, then z: whole slices (each pass copies already-filled data).
  const int x0 = in.lo[0] - v.box.lo[0], x1 = in.hi[0] - v.box.lo[0];
  for (int k = 0; k < s[2]; ++k)
    for (int j = 0; j < s[1]; ++j) {
      std::uint8_t* r = b + k * slice + j * row;
      for (int i = 0; i < x0; ++i) std::memcpy(r + i * vs, r + x0 * vs, vs);
      for (int i = x1 + 1; i < s[0]; ++i) std::memcpy(r + i * vs, r + x1 * vs, vs);
    }
  const int y0 = in.lo[1] - v.box.lo[1], y1 = in.hi[1] - v.box.lo[1];
  for (int k = 0; k < s[2]; ++k) {
    std::uint8_t* sl = b + k * slice;
    for (int j = 0; j < y0; ++j) std::memcpy(sl + j * row, sl + y0 * row, row);
    for (int j = y1 + 1; j < s[1]; ++j) std::memcpy(sl + j * row, sl + y1 * row, row);
  }
  const int z0 = in.lo[2] - v.box.lo[2], z1 = in.hi[2] - v.box.lo[2];
  for (int k = 0; k < z0; ++k) std::memcpy(b + k * slice, b + z0 * slice, slice);
  for (int k = z1 + 1; k < s[2]; ++k) std::memcpy(b + k * slice, b + z1 * slice, slice);
  return v;
}

// The part `sub` of a volume covering `vol`, as a contiguous df3 body.
std::vector<std::uint8_t> cut(const HaloVolume& v, const config::CellBox& sub, int vs) {
  const auto s = v.box.size(), t = sub.size();
  const std::size_t row = static_cast<std::size_t>(s[0]) * vs, slice = row * s[1];
  const std::size_t trow = static_cast<std::size_t>(t[0]) * vs;
  std::vector<std::uint8_t> out(trow * t[1] * t[2]);
  std::uint8_t* d = out.data();
  for (int k = 0; k < t[2]; ++k)
    for (int j = 0; j < t[1]; ++j, d += trow)
      std::memcpy(d,
                  v.bytes.data() + (sub.lo[2] - v.box.lo[2] + k) * slice +
                      (sub.lo[1] - v.box.lo[1] + j) * row +
                      static_cast<std::size_t>(sub.lo[0] - v.box.lo[0]) * vs,
                  trow);
  return out;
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

scene::PatchMap patch_map(const RunConfig& run, const std::vector<const Payload*>& payloads) {
  scene::PatchMap map;
  for (const Payload* p : payloads) {
    auto& boxes = map[p->item][p->rank];
    if (static_cast<int>(boxes.size()) <= p->patch) boxes.resize(p->patch + 1);
    boxes[p->patch] = own_box(run.povray.densfields[p->item], *p);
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
  const scene::PatchMap map =
      cfg.layout == config::Layout::Patches ? patch_map(run, valid) : scene::PatchMap{};
  scene::QuantizeStats stats;
  for (const auto& df : cfg.densfields) {
    // Interpolation 2 quantizes into the tricubic headroom (df3.hpp); the include decodes with it.
    const scene::Quantizer q(df.range_lo, df.range_hi, df.precision, df.interpolation);
    std::vector<const Payload*> mine;
    for (const Payload* p : valid)
      if (p->item == df.id) mine.push_back(p);
    if (cfg.layout == config::Layout::Seamless || df.halo() > 0) {
      // One volume stitched from every rank (with interpolation, grown by its halo): POV-Ray
      // interpolates across what were patch borders, and in layout patches every patch's halo is cut
      // from it, so it holds the neighbours' real values.
      const HaloVolume v = halo_volume(q, df, mine, stats);
      if (v.covered != df.shipped.cells())
        w.problems.push_back("DensField " + std::to_string(df.id) + ": " + std::to_string(v.covered) +
                             " of " + std::to_string(df.shipped.cells()) + " cells arrived (the rest are 0)");
      if (cfg.layout == config::Layout::Seamless) {
        const std::string rel = scene::df3_path_seamless(df.id, frame.frame);
        scene::write_df3(out_dir + "/" + rel, v.box.size(), df.precision, v.bytes.data());
        w.files.push_back(rel);
        w.bytes += v.bytes.size() + 6;
      } else {
        for (const Payload* p : mine) {
          const config::CellBox own = own_box(df, *p);
          if (own.empty()) continue;  // halo cells only: they are in its neighbours' df3s
          const config::CellBox sub = own.grown(df.halo());
          const std::vector<std::uint8_t> body = cut(v, sub, df.precision);
          const std::string rel = scene::df3_path_patch(df.id, p->rank, p->patch, frame.frame);
          scene::write_df3(out_dir + "/" + rel, sub.size(), df.precision, body.data());
          w.files.push_back(rel);
          w.bytes += body.size() + 6;
        }
      }
    } else {
      for (const Payload* p : mine) {
        std::vector<std::uint8_t> vol(static_cast<std::size_t>(p->box.cells()) * df.precision);
        stats += quantize_into(q, *p, p->box, vol.data());
        const std::string rel = scene::df3_path_patch(df.id, p->rank, p->patch, frame.frame);
        scene::write_df3(out_dir + "/" + rel, p->box.size(), df.precision, vol.data());
        w.files.push_back(rel);
        w.bytes += vol.size() + 6;
      }
    }
    if (cfg.layout == config::Layout::Patches) {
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
