#include "povstream/server/stages/vectorfield_stage.hpp"

#include <cmath>
#include <cstring>

#include "../cluster/payload_exchange.hpp"
#include "povstream/scene/vectorfield.hpp"
#include "povstream/server/cluster/comm.hpp"

namespace povstream::server::stages {
namespace {

std::string check(const config::VectorFieldSpec& vf, const Payload& p) {
  const std::string from = "rank " + std::to_string(p.rank) + " sent VectorField " + std::to_string(vf.id);
  if (p.type != ValueType::Float32 && p.type != ValueType::Float64)
    return from + " as " + value_type_name(p.type) + " values: a VectorField is floating point";
  if (!p.gridded || p.components != 3)
    return from +
           (p.gridded ? " with " + std::to_string(p.components) + " components per sample"
                      : std::string(" as records")) +
           ": a VectorField has 3 components per sample of its lattice";
  const std::size_t expect = static_cast<std::size_t>(p.box.cells()) * 3 * value_size(p.type);
  if (p.bytes() != expect || !vf.sample_box().contains(p.box))
    return from + ": " + std::to_string(p.bytes()) + " bytes for samples " + p.box.str() + ", expected " +
           std::to_string(expect) + " inside " + vf.sample_box().str();
  return "";
}

template <class T>
void place(const Payload& p, scene::VectorGrid& g) {
  const T* v = static_cast<const T*>(p.data());
  const auto s = p.box.size();
  for (int k = 0; k < s[2]; ++k)
    for (int j = 0; j < s[1]; ++j) {
      const std::size_t at =
          3 * (static_cast<std::size_t>(p.box.lo[0] - 1) +
               static_cast<std::size_t>(g.n[0]) * (static_cast<std::size_t>(p.box.lo[1] - 1 + j) +
                                                   static_cast<std::size_t>(g.n[1]) * (p.box.lo[2] - 1 + k)));
      for (int i = 0; i < 3 * s[0]; ++i) g.values[at + i] = static_cast<double>(*v++);
    }
}

scene::StreamlineOptions options(const config::VectorFieldSpec::Streamlines& l) {
  scene::StreamlineOptions o;
  o.step = l.step;
  o.max_length = l.length;
  o.stop_speed = l.stop;
  using D = config::VectorFieldSpec::Direction;
  o.direction = l.direction == D::Forward    ? scene::StreamDirection::Forward
                : l.direction == D::Backward ? scene::StreamDirection::Backward
                                             : scene::StreamDirection::Both;
  return o;
}

scene::VectorGrid assemble(const RunConfig& run, const std::vector<Payload>& payloads, int id,
                           std::vector<std::string>& problems) {
  const config::VectorFieldSpec& vf = run.povray.vectorfields.at(static_cast<std::size_t>(id));
  scene::VectorGrid g;
  g.n = vf.samples();
  g.spacing = vf.stride;
  for (int a = 0; a < 3; ++a) g.origin[a] = vf.box.lo[a] - 0.5;  // the centre of the box's first cell
  g.values.assign(static_cast<std::size_t>(vf.sample_box().cells()) * 3, 0.0);
  std::int64_t covered = 0;
  for (const Payload& p : payloads) {
    if (p.item != id) continue;
    if (const std::string why = check(vf, p); !why.empty()) {
      problems.push_back(why);
      continue;
    }
    if (p.type == ValueType::Float64)
      place<double>(p, g);
    else
      place<float>(p, g);
    covered += p.box.cells();
  }
  if (covered != vf.sample_box().cells())
    problems.push_back("VectorField " + std::to_string(id) + ": " + std::to_string(covered) + " of " +
                       std::to_string(vf.sample_box().cells()) + " samples arrived (the rest are 0: walls)");
  return g;
}

}  // namespace

scene::VectorGrid assemble_vectorfield(const RunConfig& run, const CompleteFrame& frame, int id,
                                       std::vector<std::string>& problems) {
  return assemble(run, frame.of(PayloadKind::VectorField), id, problems);
}

std::string VectorFieldStage::globals_section(const RunConfig& run) const {
  return scene::vectorfields_section(run.povray);
}

void VectorFieldStage::write(const RunConfig& run, const CompleteFrame& frame, const std::string&,
                             WrittenFrame& w) const {
  if (run.povray.vectorfields.empty()) return;
  // K processes: the lattice is small (every stride-th cell), so process 0 takes every process's samples
  // and writes the includes as one process does; the others write nothing.
  cluster::Comm& comm = frame.processes();
  std::vector<Payload> gathered;
  if (comm.size() > 1) {
    std::vector<const Payload*> mine;
    for (const Payload& p : frame.of(PayloadKind::VectorField)) mine.push_back(&p);
    gathered = cluster::gather_payloads(comm, mine, 0);
    if (comm.rank() != 0) return;
  }
  const std::vector<Payload>& payloads = comm.size() > 1 ? gathered : frame.of(PayloadKind::VectorField);
  for (const config::VectorFieldSpec& vf : run.povray.vectorfields) {
    const scene::VectorGrid grid = assemble(run, payloads, vf.id, w.problems);
    std::vector<scene::Streamline> lines;
    if (vf.streamlines) {
      std::vector<std::array<double, 3>> seeds;
      seeds.reserve(vf.streamlines->seeds.size());
      for (const config::Vec3& s : vf.streamlines->seeds) {
        std::array<double, 3> p{s.x, s.y, s.z};
        // A lattice one sample thick along an axis is the plane of that layer of cells' centres: a seed
        // anywhere in the layer starts on the plane.
        for (int a = 0; a < 3; ++a)
          if (grid.n[a] == 1 && std::abs(p[a] - grid.origin[a]) <= 0.5) p[a] = grid.origin[a];
        seeds.push_back(p);
      }
      lines = scene::integrate_streamlines(grid, seeds, options(*vf.streamlines));
    }
    w.scene_files.push_back({scene::vectorfield_frame_path(vf.id, frame.frame),
                             scene::vectorfield_frame_inc(vf, frame.frame, grid, lines)});
  }
}

}  // namespace povstream::server::stages
