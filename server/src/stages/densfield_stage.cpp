#include "povstream/server/stages/densfield_stage.hpp"

#include <cstring>

#include "../cluster/deferred_failure.hpp"
#include "../cluster/payload_exchange.hpp"
#include "povstream/scene/df3.hpp"
#include "povstream/server/cluster/comm.hpp"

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

// Within a volume of `box` filled inside `in`, the cells outside `in` repeat the nearest cell of `in` (each
// voxel the value of its point clamped into `in`), so POV-Ray's interpolation clamps to the boundary cell
// beyond the domain's walls instead of wrapping around to the opposite face.
void repeat_boundary(std::uint8_t* b, const config::CellBox& box, const config::CellBox& in, std::size_t vs) {
  const auto s = box.size();
  const std::size_t row = static_cast<std::size_t>(s[0]) * vs, slice = row * s[1];
  // x: within every row, then y: whole rows, then z: whole slices (each pass copies already-filled data).
  const int x0 = in.lo[0] - box.lo[0], x1 = in.hi[0] - box.lo[0];
  for (int k = 0; k < s[2]; ++k)
    for (int j = 0; j < s[1]; ++j) {
      std::uint8_t* r = b + k * slice + j * row;
      for (int i = 0; i < x0; ++i) std::memcpy(r + i * vs, r + x0 * vs, vs);
      for (int i = x1 + 1; i < s[0]; ++i) std::memcpy(r + i * vs, r + x1 * vs, vs);
    }
  const int y0 = in.lo[1] - box.lo[1], y1 = in.hi[1] - box.lo[1];
  for (int k = 0; k < s[2]; ++k) {
    std::uint8_t* sl = b + k * slice;
    for (int j = 0; j < y0; ++j) std::memcpy(sl + j * row, sl + y0 * row, row);
    for (int j = y1 + 1; j < s[1]; ++j) std::memcpy(sl + j * row, sl + y1 * row, row);
  }
  const int z0 = in.lo[2] - box.lo[2], z1 = in.hi[2] - box.lo[2];
  for (int k = 0; k < z0; ++k) std::memcpy(b + k * slice, b + z0 * slice, slice);
  for (int k = z1 + 1; k < s[2]; ++k) std::memcpy(b + k * slice, b + z1 * slice, slice);
}

// The DensField box grown by the interpolation's halo, filled from every rank's shipped cells; the layers
// beyond the domain's walls (outside `shipped`) repeat the boundary layer (repeat_boundary).
struct HaloVolume {
  config::CellBox box;
  std::vector<std::uint8_t> bytes;
};

HaloVolume halo_volume(const scene::Quantizer& q, const config::DensFieldSpec& df,
                       const std::vector<const Payload*>& mine, scene::QuantizeStats& stats) {
  HaloVolume v;
  v.box = df.box.grown(df.halo());
  const auto s = v.box.size();
  const std::size_t vs = q.precision(), row = static_cast<std::size_t>(s[0]) * vs, slice = row * s[1];
  v.bytes.assign(slice * s[2], 0);
  for (const Payload* p : mine) stats += quantize_into(q, *p, v.box, v.bytes.data());
  if (df.halo() > 0) repeat_boundary(v.bytes.data(), v.box, df.shipped, vs);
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

// Copies the voxels of `cells` (inside both boxes) from a volume over `from` to one over `to` (x fastest).
void copy_cells(const std::uint8_t* src, const config::CellBox& from, std::uint8_t* dst,
                const config::CellBox& to, const config::CellBox& cells, std::size_t vs) {
  const auto fs = from.size(), ts = to.size(), cs = cells.size();
  const std::size_t n = static_cast<std::size_t>(cs[0]) * vs;
  for (int k = 0; k < cs[2]; ++k)
    for (int j = 0; j < cs[1]; ++j) {
      const int y = cells.lo[1] + j, z = cells.lo[2] + k;
      const std::size_t a = ((static_cast<std::size_t>(z - from.lo[2]) * fs[1] + (y - from.lo[1])) * fs[0] +
                             (cells.lo[0] - from.lo[0])) * vs;
      const std::size_t b = ((static_cast<std::size_t>(z - to.lo[2]) * ts[1] + (y - to.lo[1])) * ts[0] +
                             (cells.lo[0] - to.lo[0])) * vs;
      std::memcpy(dst + b, src + a, n);
    }
}

// The cells of `box` that none of `taken` holds, as disjoint boxes.
std::vector<config::CellBox> without(const config::CellBox& box, const std::vector<config::CellBox>& taken) {
  std::vector<config::CellBox> left{box};
  for (const config::CellBox& t : taken) {
    std::vector<config::CellBox> next;
    for (config::CellBox rest : left) {
      const config::CellBox cut = rest.intersect(t);
      if (cut.empty()) {
        next.push_back(rest);
        continue;
      }
      for (int a = 0; a < 3; ++a) {
        if (rest.lo[a] < cut.lo[a]) {
          config::CellBox s = rest;
          s.hi[a] = cut.lo[a] - 1;
          next.push_back(s);
          rest.lo[a] = cut.lo[a];
        }
        if (rest.hi[a] > cut.hi[a]) {
          config::CellBox s = rest;
          s.lo[a] = cut.hi[a] + 1;
          next.push_back(s);
          rest.hi[a] = cut.hi[a];
        }
      }
    }
    left = std::move(next);
  }
  return left;
}

// The voxels of the seamless volume `vol` that take their value from patch `p` (inside `shipped`): its
// cells, and beyond every wall it touches the layers that repeat it. Clamping a voxel into `shipped` lands
// in exactly one patch, so these boxes of the patches do not overlap and cover the volume.
config::CellBox reach(const config::CellBox& shipped, const config::CellBox& vol, const config::CellBox& p) {
  config::CellBox r = p;
  for (int a = 0; a < 3; ++a) {
    if (p.lo[a] == shipped.lo[a]) r.lo[a] = vol.lo[a];
    if (p.hi[a] == shipped.hi[a]) r.hi[a] = vol.hi[a];
  }
  return r;
}

// Layout seamless with K processes: each writes the rows of its patches (and of the layers that repeat
// them) into the one df3, process 0 the header. Returns the df3's CRC-32.
std::uint32_t write_seamless_together(cluster::Comm& comm, const scene::Quantizer& q, const config::DensFieldSpec& df,
                             const std::vector<const Payload*>& mine, const std::string& path,
                             scene::QuantizeStats& stats) {
  const config::CellBox vol = df.box.grown(df.halo());
  const auto s = vol.size();
  const std::size_t vs = q.precision(), row = static_cast<std::size_t>(s[0]) * vs, slice = row * s[1];
  const std::array<std::uint8_t, 6> header = scene::df3_header(s);
  std::vector<cluster::FilePiece> pieces;
  if (comm.rank() == 0) pieces.push_back({0, header.data(), header.size()});
  std::vector<std::vector<std::uint8_t>> parts(mine.size());
  for (std::size_t i = 0; i < mine.size(); ++i) {
    const Payload& p = *mine[i];
    const config::CellBox r = reach(df.shipped, vol, p.box);
    const auto rs = r.size();
    std::vector<std::uint8_t>& part = parts[i];
    part.assign(static_cast<std::size_t>(r.cells()) * vs, 0);
    stats += quantize_into(q, p, r, part.data());
    repeat_boundary(part.data(), r, p.box, vs);
    const std::size_t prow = static_cast<std::size_t>(rs[0]) * vs;
    for (int k = 0; k < rs[2]; ++k)
      for (int j = 0; j < rs[1]; ++j) {
        const std::uint64_t at = header.size() + (r.lo[2] - vol.lo[2] + k) * slice +
                                 (r.lo[1] - vol.lo[1] + j) * row +
                                 static_cast<std::size_t>(r.lo[0] - vol.lo[0]) * vs;
        const std::uint8_t* data = part.data() + (static_cast<std::size_t>(k) * rs[1] + j) * prow;
        cluster::FilePiece* last = pieces.empty() ? nullptr : &pieces.back();
        if (last && last->offset + last->size == at && static_cast<const std::uint8_t*>(last->data) + last->size == data)
          last->size += prow;  // the next row in the file and in memory (the patch spans the volume's x)
        else
          pieces.push_back({at, data, prow});
      }
  }
  return comm.write_file(path, header.size() + static_cast<std::uint64_t>(vol.cells()) * vs, pieces);
}

// Layout patches with interpolation and K processes: a patch's df3 holds its cells and the halo around
// them, some of which other processes hold. Each process sends every other exactly the cells of its
// payloads that the other's patches read (their boxes grown by the halo, known to all from `everyone`),
// as quantized codes, and builds its own patches' df3s from its payloads and what it received.
void write_patches_together(cluster::Comm& comm, const scene::Quantizer& q, const config::DensFieldSpec& df,
                            const std::vector<const Payload*>& mine,
                            const std::vector<std::vector<Payload>>& everyone, std::uint64_t frame,
                            const std::string& out_dir, WrittenFrame& w, scene::QuantizeStats& stats,
                            cluster::DeferredFailure& failure) {
  const int h = df.halo();
  const std::size_t vs = q.precision();
  // Each payload quantized once (its NaNs counted once), as one process quantizes it into its volume.
  std::vector<std::vector<std::uint8_t>> codes(mine.size());
  for (std::size_t i = 0; i < mine.size(); ++i) {
    codes[i].assign(static_cast<std::size_t>(mine[i]->box.cells()) * vs, 0);
    stats += quantize_into(q, *mine[i], mine[i]->box, codes[i].data());
  }
  const int me = comm.rank(), k = comm.size();
  std::vector<cluster::Bytes> to(static_cast<std::size_t>(k));
  for (int other = 0; other < k; ++other) {
    if (other == me) continue;
    std::vector<config::CellBox> reads;  // the shipped cells the other's df3s hold
    for (const Payload& o : everyone[static_cast<std::size_t>(other)]) {
      const config::CellBox own = o.item == df.id ? own_box(df, o) : config::CellBox{};
      if (!own.empty()) reads.push_back(own.grown(h).intersect(df.shipped));
    }
    cluster::BytesWriter out(to[static_cast<std::size_t>(other)]);
    for (std::size_t i = 0; i < mine.size(); ++i) {
      std::vector<config::CellBox> sent;  // each cell once, though several of its patches read it
      for (const config::CellBox& r : reads)
        for (const config::CellBox& piece : without(mine[i]->box.intersect(r), sent)) {
          if (piece.empty()) continue;
          out.box(piece);
          copy_cells(codes[i].data(), mine[i]->box, out.grow(static_cast<std::size_t>(piece.cells()) * vs), piece,
                     piece, vs);
          sent.push_back(piece);
        }
    }
  }
  const std::vector<cluster::Bytes> from = comm.alltoall(to);
  struct Piece {
    config::CellBox box;
    const std::uint8_t* codes;
  };
  std::vector<Piece> got;
  for (const cluster::Bytes& b : from)
    for (cluster::BytesReader r(b); !r.done();) {
      const config::CellBox box = r.box();
      got.push_back({box, r.take(static_cast<std::size_t>(box.cells()) * vs)});
    }
  for (const Payload* p : mine) {
    const config::CellBox own = own_box(df, *p);
    if (own.empty()) continue;  // halo cells only: they are in its neighbours' df3s
    const config::CellBox sub = own.grown(h);
    std::vector<std::uint8_t> body(static_cast<std::size_t>(sub.cells()) * vs, 0);
    for (std::size_t i = 0; i < mine.size(); ++i) {
      const config::CellBox c = mine[i]->box.intersect(sub);
      if (!c.empty()) copy_cells(codes[i].data(), mine[i]->box, body.data(), sub, c, vs);
    }
    for (const Piece& g : got) {
      const config::CellBox c = g.box.intersect(sub);
      if (!c.empty()) copy_cells(g.codes, g.box, body.data(), sub, c, vs);
    }
    repeat_boundary(body.data(), sub, sub.intersect(df.shipped), vs);
    const std::string rel = scene::df3_path_patch(df.id, p->rank, p->patch, frame);
    failure.run([&] {
      scene::write_df3(out_dir + "/" + rel, sub.size(), static_cast<int>(vs), body.data());
      w.files.push_back(rel);
      w.bytes += body.size() + 6;
    });
  }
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
  cluster::Comm& comm = frame.processes();
  const bool one = comm.size() == 1, lead = comm.rank() == 0;
  const std::vector<const Payload*> valid = valid_densfield_payloads(run, frame, &w.problems);
  // Layout patches with K processes: every process's payloads (where they lie, not their values), for
  // the halos and for the frame's includes, which process 0 writes.
  std::vector<std::vector<Payload>> everyone;
  std::vector<const Payload*> placed;
  if (cfg.layout == config::Layout::Patches && !one) {
    everyone = cluster::allgather_payload_fields(comm, valid);
    for (const auto& list : everyone)
      for (const Payload& p : list) placed.push_back(&p);
  }
  const scene::PatchMap map =
      cfg.layout == config::Layout::Patches ? patch_map(run, one ? valid : placed) : scene::PatchMap{};
  scene::QuantizeStats stats;
  cluster::DeferredFailure failure(comm);
  for (const auto& df : cfg.densfields) {
    // Interpolation 2 quantizes into the tricubic headroom (df3.hpp); the include decodes with it.
    const scene::Quantizer q(df.range_lo, df.range_hi, df.precision, df.interpolation);
    std::vector<const Payload*> mine;
    for (const Payload* p : valid)
      if (p->item == df.id) mine.push_back(p);
    if (cfg.layout == config::Layout::Seamless || df.halo() > 0) {
      std::int64_t covered = 0;
      for (const Payload* p : mine) covered += p->box.cells();
      covered = comm.sum(covered);
      if (lead && covered != df.shipped.cells())
        w.problems.push_back("DensField " + std::to_string(df.id) + ": " + std::to_string(covered) + " of " +
                             std::to_string(df.shipped.cells()) + " cells arrived (the rest are 0)");
      const std::string seamless = scene::df3_path_seamless(df.id, frame.frame);
      if (!one && cfg.layout == config::Layout::Seamless) {
        const std::uint32_t crc = write_seamless_together(comm, q, df, mine, out_dir + "/" + seamless, stats);
        if (lead) {
          w.files.push_back(seamless);
          w.checksums[seamless] = crc;
          w.bytes += static_cast<std::uint64_t>(df.box.grown(df.halo()).cells()) * df.precision + 6;
        }
      } else if (!one) {
        write_patches_together(comm, q, df, mine, everyone, frame.frame, out_dir, w, stats, failure);
      } else {
        // One volume stitched from every rank (with interpolation, grown by its halo): POV-Ray
        // interpolates across what were patch borders, and in layout patches every patch's halo is cut
        // from it, so it holds the neighbours' real values.
        const HaloVolume v = halo_volume(q, df, mine, stats);
        if (cfg.layout == config::Layout::Seamless) {
          scene::write_df3(out_dir + "/" + seamless, v.box.size(), df.precision, v.bytes.data());
          w.files.push_back(seamless);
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
      }
    } else {
      for (const Payload* p : mine) {
        std::vector<std::uint8_t> vol(static_cast<std::size_t>(p->box.cells()) * df.precision);
        stats += quantize_into(q, *p, p->box, vol.data());
        const std::string rel = scene::df3_path_patch(df.id, p->rank, p->patch, frame.frame);
        failure.run([&] {
          scene::write_df3(out_dir + "/" + rel, p->box.size(), df.precision, vol.data());
          w.files.push_back(rel);
          w.bytes += vol.size() + 6;
        });
      }
    }
    if (cfg.layout == config::Layout::Patches && lead) {
      // The frame's own include: which ranks and patches this frame has, and their sum.
      const auto it = map.find(df.id);
      w.scene_files.push_back({scene::densfield_frame_inc_path(df.id, frame.frame),
                               scene::densfield_frame_inc(
                                   df, it == map.end() ? scene::ProcessPatches{} : it->second, frame.frame)});
    }
  }
  failure.throw_if_any();
  const std::int64_t nan = comm.sum(static_cast<std::int64_t>(stats.nan));
  if (lead && nan > 0) w.problems.push_back(std::to_string(nan) + " NaN values written as 0");
}

}  // namespace povstream::server::stages
