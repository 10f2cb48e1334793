#include "surface_slabs.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <stdexcept>

#include "povstream.pb.h"
#include "povstream/mesh/simplify.hpp"
#include "povstream/mesh/slab.hpp"
#include "povstream/scene/freesurface.hpp"
#include "../cluster/deferred_failure.hpp"
#include "povstream/server/cluster/comm.hpp"
#include "surface_blocks.hpp"

namespace povstream::server::stages::surface {
namespace {

using cluster::Bytes;
using cluster::Comm;
using cluster::together;

void put_bytes(Bytes& b, const void* data, std::size_t n) {
  const auto* p = static_cast<const std::uint8_t*>(data);
  b.insert(b.end(), p, p + n);
}
template <class V>
void put(Bytes& b, const V& v) {
  put_bytes(b, &v, sizeof v);
}

// Reads back what put() wrote, in order.
class Reader {
 public:
  explicit Reader(const Bytes& b) : b_(b) {}
  bool done() const { return at_ >= b_.size(); }
  const std::uint8_t* take(std::size_t n) {
    if (b_.size() - at_ < n) throw std::logic_error("surface: a server process's message is cut short");
    const std::uint8_t* p = b_.data() + at_;
    at_ += n;
    return p;
  }
  template <class V>
  V get() {
    V v;
    std::memcpy(&v, take(sizeof v), sizeof v);
    return v;
  }

 private:
  const Bytes& b_;
  std::size_t at_ = 0;
};

// Every process's counts, by process, on every process (one collective for several).
std::vector<std::vector<std::int64_t>> allgather_counts(Comm& comm, const std::vector<std::int64_t>& mine) {
  Bytes b;
  put_bytes(b, mine.data(), mine.size() * sizeof(std::int64_t));
  std::vector<std::vector<std::int64_t>> all;
  for (const Bytes& from : comm.allgather(b)) {
    all.emplace_back(mine.size());
    std::memcpy(all.back().data(), from.data(), std::min(from.size(), mine.size() * sizeof(std::int64_t)));
  }
  return all;
}

std::vector<std::int64_t> summed(const std::vector<std::vector<std::int64_t>>& by_process) {
  std::vector<std::int64_t> s(by_process.empty() ? 0 : by_process[0].size(), 0);
  for (const auto& p : by_process)
    for (std::size_t i = 0; i < s.size(); ++i) s[i] += p[i];
  return s;
}

// The slabs of K processes: the planes each owns, the sample planes each reads.
struct Slabs {
  std::vector<mesh::PlaneRange> planes, reads;
  Slabs(int nz, int processes, mesh::NormalSource normals) {
    for (int q = 0; q < processes; ++q) {
      planes.push_back(mesh::slab_planes(nz, true, q, processes));
      reads.push_back(mesh::slab_samples(planes.back(), nz, normals));
    }
  }
  // The process that owns plane z (-1: none, beyond the volume).
  int owner(int z) const {
    for (std::size_t q = 0; q < planes.size(); ++q)
      if (planes[q].contains(z)) return int(q);
    return -1;
  }
};

// One file of fixed texts with every process's parts between them: fixed[0], every process's parts[0] in
// process order, fixed[1], ..., fixed.back() (one more fixed text than parts). Every process computes the
// same fixed texts (they depend on the whole mesh's counts only); process 0 writes them.
struct Written {
  std::uint64_t size = 0;
  std::uint32_t crc = 0;
};
Written write_together(Comm& comm, const std::string& path, const std::vector<std::string>& fixed,
                       const std::vector<std::string>& parts) {
  std::vector<std::int64_t> sizes;
  for (const auto& p : parts) sizes.push_back(std::int64_t(p.size()));
  const auto by_process = allgather_counts(comm, sizes);
  const bool lead = comm.rank() == 0;
  std::vector<cluster::FilePiece> pieces;
  std::uint64_t at = 0;
  for (std::size_t i = 0; i < fixed.size(); ++i) {
    if (lead && !fixed[i].empty()) pieces.push_back({at, fixed[i].data(), fixed[i].size()});
    at += fixed[i].size();
    if (i == parts.size()) break;
    for (int q = 0; q < comm.size(); ++q) {
      if (q == comm.rank() && !parts[i].empty()) pieces.push_back({at, parts[i].data(), parts[i].size()});
      at += std::uint64_t(by_process[q][i]);
    }
  }
  const std::uint32_t crc = comm.write_file(path, at, pieces);
  return {at, crc};
}

std::string text_of(const mesh::Mesh& part, mesh::Mesh2Section section, int digits) {
  std::string s;
  mesh::write_mesh2_items(part, section, digits, [&s](std::string_view block) { s += block; });
  return s;
}

Bytes bytes_of(const mesh::Mesh& m) {
  Bytes b;
  put(b, std::uint64_t(m.vertices.size()));
  put(b, std::uint64_t(m.normals.size()));
  put(b, std::uint64_t(m.triangles.size()));
  put_bytes(b, m.vertices.data(), m.vertices.size() * sizeof(m.vertices[0]));
  put_bytes(b, m.normals.data(), m.normals.size() * sizeof(m.normals[0]));
  put_bytes(b, m.triangles.data(), m.triangles.size() * sizeof(m.triangles[0]));
  return b;
}

template <class V>
void append(std::vector<V>& to, Reader& r, std::uint64_t n) {
  const std::size_t at = to.size();
  to.resize(at + n);
  if (n) std::memcpy(&to[at], r.take(n * sizeof(V)), n * sizeof(V));
}

// `simplify` works on the whole mesh: the parts are gathered to process 0 (the one case where the mesh
// is), which makes the one process's text. Returns the text on process 0, "" on the others.
std::string simplified_text(Comm& comm, const mesh::Mesh& part, std::uint64_t frame,
                            const config::FreeSurfaceSpec& fs) {
  const auto parts = comm.gather(bytes_of(part), 0);
  if (comm.rank() != 0) return "";
  mesh::Mesh whole;
  for (const Bytes& b : parts) {
    Reader r(b);
    const auto nv = r.get<std::uint64_t>(), nn = r.get<std::uint64_t>(), nt = r.get<std::uint64_t>();
    append(whole.vertices, r, nv);
    append(whole.normals, r, nn);
    append(whole.triangles, r, nt);
  }
  mesh::SimplifyOptions so;
  so.max_distance = fs.simplify;
  const mesh::Mesh m = mesh::simplify(whole, so);
  return scene::freesurface_mesh_inc(frame, fs.iso(), m.triangles.size(), m.vertices.size(),
                                     mesh::mesh2_sdl(m, {}, fs.digits.value_or(mesh::kDefaultDigits)));
}

// Writes the frame's include from every process's part.
Written write_include(Comm& comm, const std::string& path, const mesh::Mesh& part, std::uint64_t frame,
                            const config::FreeSurfaceSpec& fs, std::uint64_t vertices, std::uint64_t triangles) {
  const int digits = fs.digits.value_or(mesh::kDefaultDigits);
  if (fs.glyphs()) {
    std::size_t mine = 0;
    std::string cones;
    together(comm, [&] { cones = scene::freesurface_glyph_cones(part.vertices, part.normals, mine); });
    const auto glyphs = std::size_t(comm.sum(std::int64_t(mine)));
    return write_together(comm, path,
                          {scene::freesurface_glyphs_head(frame, fs.iso(), glyphs),
                           scene::freesurface_glyphs_tail(glyphs)},
                          {cones});
  }
  if (fs.simplify > 0) {
    std::string text;
    together(comm, [&] { text = simplified_text(comm, part, frame, fs); });  // process 0's work after a gather
    const auto size = std::uint64_t(comm.sum(std::int64_t(text.size())));  // process 0's text is the file
    return {size, comm.write_file(path, size, {{0, text.data(), text.size()}})};
  }
  if (triangles == 0) return write_together(comm, path, {scene::freesurface_mesh_inc(frame, fs.iso(), 0, 0, "")}, {});
  using S = mesh::Mesh2Section;
  std::vector<std::string> texts;
  together(comm, [&] {
    texts = {text_of(part, S::Vertices, digits), text_of(part, S::Normals, digits), text_of(part, S::Faces, digits)};
  });
  return write_together(comm, path,
                        {scene::freesurface_mesh_head(frame, fs.iso(), triangles, vertices) +
                             mesh::mesh2_open(S::Vertices, vertices),
                         mesh::mesh2_open(S::Normals, vertices), mesh::mesh2_open(S::Faces, triangles),
                         mesh::mesh2_close({})},
                        texts);
}

// Every usable block's cells that each process reads, as dense boxes: the box (lo, hi), its fill levels,
// and with normals 3 floats per cell (NaN where the block has none: the receiver leaves those cells as
// they are, as one process's placement does).
struct Outgoing {
  std::vector<Bytes> to;
  std::uint64_t covered = 0, non_finite_normals = 0;
};

template <class T>
Outgoing cut_blocks(const std::vector<const Block*>& usable, bool with_normals, const Slabs& slabs,
                       std::vector<std::string>& problems) {
  Outgoing out;
  out.to.resize(slabs.planes.size());
  Masks masks;
  std::vector<T> values;
  std::vector<float> normals;
  for (const Block* b : usable) {
    const std::string problem = decode_block(*b, with_normals, masks);
    if (!problem.empty()) {
      problems.push_back(problem);
      continue;
    }
    const config::CellBox& box = b->box();
    const Dense own{box.lo, {box.hi[0] - box.lo[0] + 1, box.hi[1] - box.lo[1] + 1, box.hi[2] - box.lo[2] + 1}};
    const std::size_t cells = static_cast<std::size_t>(box.cells()), plane = std::size_t(own.dims[0]) * own.dims[1];
    values.assign(cells, T(0));
    place(*b, masks, own, values.data());
    if (with_normals) {
      normals.assign(3 * cells, std::numeric_limits<float>::quiet_NaN());
      out.non_finite_normals += place_normals(*b, masks, own, normals.data());
    }
    out.covered += cells;
    for (std::size_t q = 0; q < out.to.size(); ++q) {
      const mesh::PlaneRange r = slabs.reads[q];  // sample planes: cells r.begin + 1 .. r.end
      const int z0 = std::max(box.lo[2], r.begin + 1), z1 = std::min(box.hi[2], r.end);
      if (r.empty() || z0 > z1) continue;
      Bytes& to = out.to[q];
      for (int a = 0; a < 3; ++a) put(to, std::int32_t(a == 2 ? z0 : box.lo[a]));
      for (int a = 0; a < 3; ++a) put(to, std::int32_t(a == 2 ? z1 : box.hi[a]));
      const std::size_t first = std::size_t(z0 - box.lo[2]) * plane, n = std::size_t(z1 - z0 + 1) * plane;
      put_bytes(to, values.data() + first, n * sizeof(T));
      if (with_normals) put_bytes(to, normals.data() + 3 * first, 3 * n * sizeof(float));
    }
  }
  return out;
}

// The sample planes `held` of the domain from what every process sent, placed in process order (the
// ranks' order): cells no block covers stay gas (0), normals (0, 0, 0).
template <class T>
void place_received(const std::vector<Bytes>& from, const std::array<int, 3>& dims, mesh::PlaneRange held,
                    bool with_normals, std::vector<T>& values, std::vector<float>& normals) {
  const std::size_t plane = std::size_t(dims[0]) * dims[1];
  const std::size_t n = held.empty() ? 0 : std::size_t(held.end - held.begin) * plane;
  values.assign(n, T(0));
  normals.assign(with_normals ? 3 * n : 0, 0.f);
  for (const Bytes& part : from) {
    Reader r(part);
    while (!r.done()) {
      std::int32_t lo[3], hi[3];
      for (auto& v : lo) v = r.get<std::int32_t>();
      for (auto& v : hi) v = r.get<std::int32_t>();
      if (lo[2] - 1 < held.begin || hi[2] > held.end)
        throw std::logic_error("surface: a server process sent planes this one does not hold");
      const std::size_t w = std::size_t(hi[0] - lo[0] + 1), rows = std::size_t(hi[1] - lo[1] + 1) * (hi[2] - lo[2] + 1);
      const std::uint8_t* v = r.take(rows * w * sizeof(T));
      const std::uint8_t* nv = with_normals ? r.take(3 * rows * w * sizeof(float)) : nullptr;
      std::size_t row = 0;
      for (int z = lo[2]; z <= hi[2]; ++z)
        for (int y = lo[1]; y <= hi[1]; ++y, ++row) {
          const std::size_t at = (std::size_t(z - 1 - held.begin) * dims[1] + std::size_t(y - 1)) * dims[0] +
                                 std::size_t(lo[0] - 1);
          std::memcpy(values.data() + at, v + row * w * sizeof(T), w * sizeof(T));
          if (!nv) continue;
          for (std::size_t x = 0; x < w; ++x) {
            float n[3];
            std::memcpy(n, nv + 3 * sizeof(float) * (row * w + x), sizeof n);
            if (!std::isnan(n[0])) std::memcpy(&normals[3 * (at + x)], n, sizeof n);
          }
        }
    }
  }
}

Bytes bytes_of(const mesh::NormalSums& sums) {
  Bytes b;
  put_bytes(b, sums.data(), sums.size() * sizeof(sums[0]));
  return b;
}

mesh::NormalSums sums_of(const Bytes& b) {
  mesh::NormalSums s(b.size() / sizeof(s[0]));
  if (!s.empty()) std::memcpy(s.data(), b.data(), s.size() * sizeof(s[0]));
  return s;
}

template <class T>
void write_typed(const RunConfig& run, const CompleteFrame& frame, const std::vector<const Block*>& usable,
                 bool with_normals, const std::string& out_dir, WrittenFrame& w) {
  Comm& comm = frame.processes();
  const bool lead = comm.rank() == 0;
  const config::FreeSurfaceSpec& fs = *run.povray.freesurface;
  const std::array<int, 3> dims = run.domain.cells;
  const auto source = with_normals ? mesh::NormalSource::Given : mesh::NormalSource::Gradient;
  const Slabs slabs(dims[2], comm.size(), source);
  const mesh::PlaneRange planes = slabs.planes[std::size_t(comm.rank())], held = slabs.reads[std::size_t(comm.rank())];

  // Each process's own steps run `together` (cluster/deferred_failure.hpp): a step that throws on one
  // process (memory, a bug) fails the frame on every process instead of leaving them in a collective.
  // 1. The fill levels this process's slab reads, from every process's blocks.
  Outgoing out;
  together(comm, [&] { out = cut_blocks<T>(usable, with_normals, slabs, w.problems); });
  const std::vector<Bytes> received = comm.alltoall(out.to);
  out.to.clear();
  std::vector<T> values;
  std::vector<float> normals;
  std::optional<mesh::SlabMesher<T>> slab;
  together(comm, [&] {
    place_received(received, dims, held, with_normals, values, normals);
    // 2. The slab's part of the mesh, its vertices numbered after those of the processes before it.
    mesh::SlabInput<T> in;
    in.values = values.empty() ? nullptr : values.data();
    in.given_normals = normals.empty() ? nullptr : normals.data();
    in.dims = dims;
    in.held = held;
    mesh::ExtractOptions o;
    o.iso = fs.iso();
    o.threads = 1;  // the writer pool meshes several frames at once
    o.normals = source;
    slab.emplace(in, o, planes);
  });
  const auto vertices = std::uint64_t(comm.sum(std::int64_t(slab->vertex_count())));
  if (vertices >= (std::uint64_t(1) << 32)) throw std::length_error("mesh: more than 2^32 vertices");
  const auto first_vertex = std::uint64_t(comm.exscan_sum(std::int64_t(slab->vertex_count())));
  together(comm, [&] { slab->make(first_vertex); });
  const auto c = summed(allgather_counts(
      comm, {std::int64_t(slab->triangle_count()), std::int64_t(slab->inward()), std::int64_t(slab->outward()),
             std::int64_t(slab->unusable()), std::int64_t(slab->non_finite_samples()), std::int64_t(out.covered),
             std::int64_t(out.non_finite_normals)}));
  const auto triangles = std::uint64_t(c[0]);
  if (triangles > 0) {
    std::vector<Bytes> to(std::size_t(comm.size()));
    together(comm, [&] {
      slab->orient(source == mesh::NormalSource::Given && c[1] > c[2]);
      const int next = planes.empty() ? -1 : slabs.owner(planes.end);
      if (c[3] > 0 && next >= 0) to[std::size_t(next)] = bytes_of(slab->seam_sums());
    });
    if (c[3] > 0) {  // some vertex's normal comes from its triangles: the seams' sums go to their owners
      mesh::NormalSums previous;
      for (const Bytes& b : comm.alltoall(to))
        if (!b.empty()) previous = sums_of(b);  // from the previous slab's owner only
      together(comm, [&] { slab->fill_unusable_normals(previous); });
    }
  }
  mesh::Mesh part;
  together(comm, [&] {
    part = slab->take();
    if (triangles == 0) part = mesh::Mesh{};  // vertices without cubes (thin, open): no mesh
  });
  values = {};
  normals = {};

  const auto cells = std::uint64_t(dims[0]) * dims[1] * dims[2];
  if (lead && std::uint64_t(c[5]) != cells) w.problems.push_back(coverage_problem(std::uint64_t(c[5]), cells));
  if (lead) count_problems(std::uint64_t(c[4]), std::uint64_t(c[6]), w.problems);

  // 3. One include, written together; listed by process 0.
  const std::string rel = scene::freesurface_frame_path(frame.frame);
  const Written file = write_include(comm, out_dir + "/" + rel, part, frame.frame, fs, vertices, triangles);
  if (lead) {
    w.files.push_back(rel);
    w.checksums[rel] = file.crc;
    w.bytes += file.size;
  }
}

}  // namespace

void write_slabs(const RunConfig& run, const CompleteFrame& frame, const std::string& out_dir, WrittenFrame& w) {
  Comm& comm = frame.processes();
  const bool lead = comm.rank() == 0;
  const auto sent = std::uint64_t(comm.sum(std::int64_t(frame.of(PayloadKind::Surface).size())));
  if (!run.povray.freesurface) {
    if (lead && sent) w.problems.push_back(ignored_problem(sent));
    return;
  }
  if (lead && sent == 0) w.problems.push_back(kNoFillLevels);
  // Problems with a process's own blocks are its own to report.
  const Blocks blocks = group_blocks(frame, w.problems);
  // The first block with values decides the type, in rank order: that of the first process with one.
  const auto mine = first_values_f64(blocks);
  bool f64 = false;
  for (const Bytes& t : comm.allgather(Bytes{std::uint8_t(mine ? 1 + *mine : 0)}))
    if (!t.empty() && t[0]) {
      f64 = t[0] == 2;
      break;
    }
  std::vector<const Block*> usable;
  bool all_normals = true;
  for (auto& [key, b] : blocks) {
    const std::string why = check(run, b, f64);
    if (!why.empty()) {
      w.problems.push_back(block_name(b) + " " + why + ": skipped");
      continue;
    }
    usable.push_back(&b);
    all_normals = all_normals && b.part[wire::SURFACE_PART_NORMALS];
  }
  // The solver's normals when every usable block of the frame has them.
  const bool with_normals = comm.all(all_normals) && comm.sum(std::int64_t(usable.size())) > 0;
  if (f64)
    write_typed<double>(run, frame, usable, with_normals, out_dir, w);
  else
    write_typed<float>(run, frame, usable, with_normals, out_dir, w);
}

}  // namespace povstream::server::stages::surface
