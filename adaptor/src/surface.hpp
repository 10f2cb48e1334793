#pragma once
// The producer of PAYLOAD_KIND_SURFACE: put_fill_levels hands over one block of fill levels (and
// optionally the solver's interface normals), and only the band the mesher reads travels, with a mask of
// which side of the iso level every cell is on (proto/povstream.proto, SurfacePart; docs/SCENE.md).
//
// One pass over the block classifies its cells (liquid: fill > iso; whether the value is its side's
// default, 1 or 0, bitwise); box dilations of the liquid/gas mask, as far as the rank sees it, then say
// which cells the mesher may read: a cell whose 5x5x5 neighbourhood holds both sides (its value), a cell
// whose 3x3x3 neighbourhood does (its normal). Cells of other ranks count as both sides (the rank cannot
// see them), cells beyond the domain as gas (the mesher's outside). Only the values that are not their
// side's default travel, so the server, which puts the defaults back, rebuilds every value the mesher
// reads bitwise, whatever the decomposition.
#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "frames.hpp"
#include "povstream/adaptor.h"
#include "povstream/config/povray_config.hpp"

namespace povstream::adaptor {

// How far from a cell the mesher reads: a vertex on a crossing edge reads the edge's two samples, its
// normal the 3x3x3 gradient at each of them; so a sample is read when it lies within 1 cell of a corner
// of a crossing cube, i.e. when the 5x5x5 cells around it hold both sides. Given normals are read at the
// corners of crossing cubes: the 3x3x3 cells around them hold both sides.
inline constexpr int kValueReach = 2;
inline constexpr int kNormalReach = 1;

// One block's band, cells of `block` in order (x fastest).
struct SurfaceBand {
  std::vector<std::uint8_t> liquid;       // 1: fill > iso (NaN is gas)
  std::vector<std::uint8_t> band;         // 1: the value travels
  std::vector<std::uint8_t> normal_band;  // 1: the normal travels (only when asked for)
  std::size_t band_cells = 0, normal_cells = 0;
  std::uint64_t non_finite = 0;
  // scratch for the dilations: the block grown by kValueReach
  std::vector<std::uint8_t> sides, dilated, dilated2, tmp;
};

// Classifies `fill` (FLOAT32 or FLOAT64, one component; `block` its interior inside `domain`).
void classify_band(const povstream_patch& fill, const config::CellBox& block,
                   const std::array<int, 3>& domain, double iso, bool normals, SurfaceBand& out);
// Copies the values of the band's cells, in order, to `out` (band_cells values of fill's type).
void gather_band_values(const povstream_patch& fill, const config::CellBox& block,
                        const std::vector<std::uint8_t>& band, void* out);
// Copies the normals (3 components, FLOAT32 or FLOAT64) of the marked cells as floats to `out`.
void gather_band_normals(const povstream_patch& normals, const config::CellBox& block,
                         const std::vector<std::uint8_t>& marked, float* out);

class SurfaceProducer {
 public:
  SurfaceProducer(const std::optional<config::FreeSurfaceSpec>& spec, const std::array<int, 3>& domain);

  bool active() const { return spec_.has_value(); }
  // `block` is the patch's interior (validate_fill_patch); `normals` (or nullptr) the same block.
  void put(const povstream_patch& fill, const povstream_patch* normals, const config::CellBox& block,
           Frames& frames);

 private:
  bool send_mask(const std::vector<std::uint8_t>& mask, wire::SurfacePart part, std::uint32_t patch,
                 const config::CellBox& block, Frames& frames);

  const std::optional<config::FreeSurfaceSpec>& spec_;
  std::array<int, 3> domain_;
  std::uint32_t patches_ = 0;  // blocks put in the current frame: a block's patch number
  std::uint64_t counted_frame_ = ~std::uint64_t(0);
  SurfaceBand band_;
  std::vector<std::uint8_t> encoded_;
};

}  // namespace povstream::adaptor
