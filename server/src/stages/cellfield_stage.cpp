#include "povstream/server/stages/cellfield_stage.hpp"

#include <algorithm>
#include <map>
#include <stdexcept>

#include "../cluster/deferred_failure.hpp"
#include "../cluster/payload_exchange.hpp"
#include "povstream/scene/atomic_file.hpp"
#include "povstream/scene/cellfield.hpp"
#include "povstream/wire/cell_mask.hpp"

namespace povstream::server::stages {
namespace {

std::string from(const Payload& p) {
  return "rank " + std::to_string(p.rank) + " sent CellField " + std::to_string(p.item) + " flag " +
         std::to_string(p.sub);
}

bool valid(const RunConfig& run, const Payload& p, std::string* why) {
  const auto& cfs = run.povray.cellfields;
  if (p.item < 0 || p.item >= static_cast<int>(cfs.size())) {
    *why = "rank " + std::to_string(p.rank) + " sent CellField " + std::to_string(p.item) +
           ", the configuration has " + std::to_string(cfs.size());
    return false;
  }
  const auto& cf = cfs[p.item];
  if (p.sub < 0 || p.sub >= static_cast<int>(cf.flags.size())) {
    *why = from(p) + ", CellField " + std::to_string(p.item) + " has " + std::to_string(cf.flags.size()) +
           " flags";
    return false;
  }
  if (p.type != ValueType::UInt8 || !p.gridded || p.components != 1) {
    *why = from(p) + " as " + (p.gridded ? std::string(value_type_name(p.type)) : std::string("records")) +
           ": a CellField mask is one uint8 per cell of a box";
    return false;
  }
  if (p.box.empty() || !cf.box.contains(p.box)) {
    *why = from(p) + " patch " + p.box.str() + " outside the CellField box " + cf.box.str();
    return false;
  }
  return true;
}

// The payload's mask, decoded; false (and why) if the bytes are not a mask of its box.
bool decode(const Payload& p, std::vector<std::uint8_t>& mask, std::string* why) {
  mask.assign(static_cast<std::size_t>(p.box.cells()), 0);
  try {
    wire::decode_cell_mask(static_cast<wire::Encoding>(p.encoding),
                           static_cast<const std::uint8_t*>(p.data()), p.bytes(), mask.size(), mask.data());
  } catch (const std::invalid_argument& e) {
    *why = from(p) + " patch " + p.box.str() + ": " + e.what();
    return false;
  }
  return true;
}

// Copies a patch's mask into its place in a mask over `vol` (x fastest).
void place(const std::vector<std::uint8_t>& patch, const config::CellBox& pb, const config::CellBox& vol,
           std::uint8_t* out) {
  const auto ps = pb.size(), vs = vol.size();
  for (int k = 0; k < ps[2]; ++k)
    for (int j = 0; j < ps[1]; ++j) {
      const std::size_t dst =
          (std::size_t(pb.lo[2] - vol.lo[2] + k) * vs[1] + (pb.lo[1] - vol.lo[1] + j)) * vs[0] +
          (pb.lo[0] - vol.lo[0]);
      const std::size_t src = (std::size_t(k) * ps[1] + j) * ps[0];
      std::copy(patch.begin() + src, patch.begin() + src + ps[0], out + dst);
    }
}

struct Decoded {
  const Payload* p;
  std::vector<std::uint8_t> mask;
};

std::string flag_objects(const RunConfig& run, const config::CellFieldSpec& cf, std::size_t flag,
                         const std::uint8_t* mask, const config::CellBox& box) {
  const scene::CellGeometry g =
      scene::build_cell_geometry(mask, box, scene::cell_build_options(run.povray, cf, flag));
  return scene::cellfield_frame_inc(cf, flag, g, mask, box);
}

void write_text(const std::string& out_dir, const std::string& rel, const std::string& text,
                WrittenFrame& w) {
  scene::write_file_atomic(out_dir + "/" + rel, text.data(), text.size());
  w.files.push_back(rel);
  w.bytes += text.size();
}

}  // namespace

std::string CellFieldStage::globals_section(const RunConfig& run) const {
  return scene::cellfields_section(run.povray);
}

std::vector<SceneFile> CellFieldStage::static_files(const RunConfig&) const {
  return {};
}

void CellFieldStage::write(const RunConfig& run, const CompleteFrame& frame, const std::string& out_dir,
                           WrittenFrame& w) const {
  const auto& cfg = run.povray;
  // With K processes each builds the objects of its share's cells; the frame's include is every
  // process's part in process order (process 0's starts with the head), written together.
  cluster::Comm& comm = frame.processes();
  const bool one = comm.size() == 1, lead = comm.rank() == 0;
  cluster::DeferredFailure failure(comm);
  std::vector<Decoded> ok;
  for (const auto& p : frame.of(PayloadKind::CellField)) {
    std::string why;
    Decoded d{&p, {}};
    if (valid(run, p, &why) && decode(p, d.mask, &why))
      ok.push_back(std::move(d));
    else
      w.problems.push_back(why);
  }
  for (const auto& cf : cfg.cellfields) {
    const std::string head = "// CellField " + std::to_string(cf.id) + ", frame " +
                             std::to_string(frame.frame) + " (step " + std::to_string(frame.step) + ")\n";
    std::string text = lead ? head : std::string();
    if (cfg.layout == config::Layout::Seamless) {
      // One mask per flag stitched from every rank (of this process's share): boxes merge across what
      // were block borders.
      for (std::size_t f = 0; f < cf.flags.size(); ++f) {
        const auto of_flag = [&](const Decoded& d) { return d.p->item == cf.id && d.p->sub == static_cast<int>(f); };
        // One process: the whole box. K: the box around its share's patches (the others' cells are not
        // here; an object never spans two shares).
        config::CellBox box = cf.box;
        if (!one) {
          box = config::CellBox{};
          for (const auto& d : ok)
            if (of_flag(d))
              for (int a = 0; a < 3; ++a) {
                box.lo[a] = box.empty() ? d.p->box.lo[a] : std::min(box.lo[a], d.p->box.lo[a]);
                box.hi[a] = box.empty() ? d.p->box.hi[a] : std::max(box.hi[a], d.p->box.hi[a]);
              }
        }
        std::vector<std::uint8_t> vol(static_cast<std::size_t>(box.cells()), 0);
        std::int64_t covered = 0;
        for (const auto& d : ok)
          if (of_flag(d)) {
            place(d.mask, d.p->box, box, vol.data());
            covered += d.p->box.cells();
          }
        covered = comm.sum(covered);
        if (lead && covered != cf.box.cells())
          w.problems.push_back("CellField " + std::to_string(cf.id) + " flag " + std::to_string(f) + ": " +
                               std::to_string(covered) + " of " + std::to_string(cf.box.cells()) +
                               " cells arrived (the rest are not drawn)");
        if (!box.empty()) text += flag_objects(run, cf, f, vol.data(), box);
      }
    } else {
      // The report's layout: each rank's objects in its own file, built from its patches alone.
      std::map<int, std::string> ranks;
      for (const auto& d : ok)
        if (d.p->item == cf.id) {
          auto& t = ranks[d.p->rank];
          t += "// rank " + std::to_string(d.p->rank) + " patch " + std::to_string(d.p->patch) + "\n";
          t += flag_objects(run, cf, static_cast<std::size_t>(d.p->sub), d.mask.data(), d.p->box);
        }
      for (const auto& [pid, t] : ranks) {
        const std::string rel = scene::cellfield_rank_inc_path(cf.id, pid, frame.frame);
        failure.run([&] { write_text(out_dir, rel, head + t, w); });
        text += "#include \"" + rel + "\"\n";
      }
    }
    const std::string rel = scene::cellfield_frame_inc_path(cf.id, frame.frame);
    if (one) {
      write_text(out_dir, rel, text, w);
    } else {
      std::uint32_t crc = 0;
      const std::uint64_t size = cluster::write_in_process_order(comm, out_dir + "/" + rel, text, &crc);
      if (lead) {
        w.files.push_back(rel);
        w.checksums[rel] = crc;
        w.bytes += size;
      }
    }
  }
  failure.throw_if_any();
}

}  // namespace povstream::server::stages
