#pragma once
// The SDL of a VectorField (docs/SCENE.md, "Vector fields"): Globals.inc's section (each VectorField's
// look, a macro of the speed, and its frame include selected by `timestep`) and the frame's include
// dat/VectorField<id>_<frame>.inc, which declares the frame's glyphs (a cone per sample along its vector)
// and streamlines (sphere_sweep tubes in pieces, each coloured by its speed). These builders take the
// assembled samples and the integrated lines (streamlines.hpp); they know nothing of the wire.
#include <cstdint>
#include <string>
#include <vector>

#include "povstream/config/povray_config.hpp"
#include "povstream/scene/streamlines.hpp"

namespace povstream::scene {

// "dat/VectorField<id>_<frame>.inc"
std::string vectorfield_frame_path(int id, std::uint64_t frame);

// Globals.inc's VectorField section ("" without VectorFields): per VectorField the look macro
// vectorfield<id>_look(s), s the speed mapped onto 0..1 by its range (its PovVisType's modifiers with
// `function { s }` as the macro's argument, or the colour map), and the frame's include, which must exist
// (an #error names the missing frame otherwise); the field is drawn when the frame has glyphs or lines.
std::string vectorfields_section(const config::PovrayConfig& cfg);

// What the frame include says of its lines, for `povstream check`-like summaries and tests.
struct VectorFieldSummary {
  std::size_t glyphs = 0, lines = 0, points = 0;
};

// The frame's include: glyphs (if the VectorField has them) at every sample of `grid` that is not solid
// and moves faster than the range's floor, and the streamlines `lines` (those of fewer than 2 points are
// left out). Coordinates are the solver frame's, cell units, written as POV-Ray <x, z, y>.
std::string vectorfield_frame_inc(const config::VectorFieldSpec& vf, std::uint64_t frame,
                                  const VectorGrid& grid, const std::vector<Streamline>& lines,
                                  VectorFieldSummary* summary = nullptr);

}  // namespace povstream::scene
