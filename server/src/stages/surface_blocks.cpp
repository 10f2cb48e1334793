#include "surface_blocks.hpp"

#include <cmath>
#include <stdexcept>

#include "povstream.pb.h"
#include "povstream/wire/cell_mask.hpp"

namespace povstream::server::stages::surface {
namespace {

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

// The first cell of the box's row (y, z) in `to`.
std::size_t row_start(const Dense& to, const config::CellBox& box, int y, int z) {
  return (std::size_t(z - to.origin[2]) * to.dims[1] + std::size_t(y - to.origin[1])) * to.dims[0] +
         std::size_t(box.lo[0] - to.origin[0]);
}

}  // namespace

const config::CellBox& Block::box() const {
  return part[wire::SURFACE_PART_LIQUID]->box;
}

std::string block_name(const Block& b) {
  return "rank " + std::to_string(b.rank) + " surface block " + std::to_string(b.patch);
}

Blocks group_blocks(const CompleteFrame& frame, std::vector<std::string>& problems) {
  Blocks blocks;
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
  return blocks;
}

std::optional<bool> first_values_f64(const Blocks& blocks) {
  for (auto& [key, b] : blocks)
    if (b.part[wire::SURFACE_PART_VALUES]) return b.part[wire::SURFACE_PART_VALUES]->type == ValueType::Float64;
  return std::nullopt;
}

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

std::string decode_block(const Block& b, bool with_normals, Masks& masks) {
  std::size_t n_liquid = 0, n_band = 0, n_marked = 0;
  std::string why;
  if (!decode(*b.part[wire::SURFACE_PART_LIQUID], masks.liquid, n_liquid, &why) ||
      !decode(*b.part[wire::SURFACE_PART_BAND], masks.band, n_band, &why))
    return block_name(b) + ": " + why + ": skipped";
  if (b.part[wire::SURFACE_PART_VALUES]->records != n_band)
    return block_name(b) + ": " + std::to_string(b.part[wire::SURFACE_PART_VALUES]->records) +
           " band values for a band of " + std::to_string(n_band) + " cells: skipped";
  if (with_normals && (!decode(*b.part[wire::SURFACE_PART_NORMAL_BAND], masks.marked, n_marked, &why) ||
                       b.part[wire::SURFACE_PART_NORMALS]->records != n_marked))
    return block_name(b) + ": normals that do not match their band" + (why.empty() ? "" : " (" + why + ")") +
           ": skipped";
  return "";
}

template <class T>
void place(const Block& b, const Masks& masks, const Dense& to, T* out) {
  const config::CellBox& box = b.box();
  const T* v = static_cast<const T*>(b.part[wire::SURFACE_PART_VALUES]->data());
  const auto &band = masks.band, &liquid = masks.liquid;
  std::size_t i = 0;
  for (int z = box.lo[2]; z <= box.hi[2]; ++z)
    for (int y = box.lo[1]; y <= box.hi[1]; ++y) {
      T* row = out + row_start(to, box, y, z);
      for (int x = 0; x <= box.hi[0] - box.lo[0]; ++x, ++i) row[x] = band[i] ? *v++ : liquid[i] ? T(1) : T(0);
    }
}
template void place<float>(const Block&, const Masks&, const Dense&, float*);
template void place<double>(const Block&, const Masks&, const Dense&, double*);

std::uint64_t place_normals(const Block& b, const Masks& masks, const Dense& to, float* out) {
  std::uint64_t bad = 0;
  const config::CellBox& box = b.box();
  const float* n = static_cast<const float*>(b.part[wire::SURFACE_PART_NORMALS]->data());
  const auto& marked = masks.marked;
  std::size_t i = 0;
  for (int z = box.lo[2]; z <= box.hi[2]; ++z)
    for (int y = box.lo[1]; y <= box.hi[1]; ++y) {
      float* row = out + 3 * row_start(to, box, y, z);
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

std::string ignored_problem(std::uint64_t payloads) {
  return std::to_string(payloads) + " surface payloads, but the configuration has no freesurface block: ignored";
}

const char* const kNoFillLevels = "no fill levels in this frame: the free surface is empty";

std::string coverage_problem(std::uint64_t covered, std::uint64_t cells) {
  return "the frame's surface blocks cover " + std::to_string(covered) + " cells of the " + std::to_string(cells) +
         " in the domain (the others count as gas)";
}

void count_problems(std::uint64_t non_finite_samples, std::uint64_t non_finite_normals,
                    std::vector<std::string>& problems) {
  if (non_finite_samples)
    problems.push_back(std::to_string(non_finite_samples) + " fill levels were NaN or infinite (gas)");
  if (non_finite_normals)
    problems.push_back(std::to_string(non_finite_normals) +
                       " normals were NaN or infinite (their vertices get their triangles' average)");
}

}  // namespace povstream::server::stages::surface
