#pragma once
// The SDL of the free surface (report Listings 11 and 12): Globals.inc's section, and the frame's include
// dat/FreeSurface_<frame>.inc, which holds one welded mesh2 (smoothsurface) or the glyphs (no
// smoothsurface: a cone per surface point along its normal). The mesh2 text itself comes from the mesher
// (povstream::mesh::mesh2_sdl); these builders know nothing of how it was made.
#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "povstream/config/povray_config.hpp"

namespace povstream::scene {

// "dat/FreeSurface_<frame>.inc"
std::string freesurface_frame_path(std::uint64_t frame);

// Globals.inc's free-surface section ("" without a freesurface block): the look macro
// povstream_freesurface_look() (the vis type's modifiers, or a light blue texture), and the frame's
// include selected by `timestep`, which must exist (an #error names the missing frame otherwise); the
// surface is drawn only when the frame has one.
std::string freesurface_section(const config::PovrayConfig& cfg);

// The frame's include in mesh mode: `mesh2` is the mesher's text of one welded mesh2 ("" for an empty
// mesh: then no object at all, an empty mesh2 being a POV-Ray parse error). It is copied verbatim after
// `#declare povstream_freesurface =`.
std::string freesurface_mesh_inc(std::uint64_t frame, double iso, std::size_t triangles, std::size_t vertices,
                                 std::string_view mesh2);

// The mesh mode's include before its mesh2 text, for a surface of `triangles` > 0 (freesurface_mesh_inc
// is this followed by the mesh2), for a mesh2 whose parts are written in different places.
std::string freesurface_mesh_head(std::uint64_t frame, double iso, std::size_t triangles,
                                  std::size_t vertices);

// The frame's include in glyph mode: one cone per point (solver frame, cell units) along its unit
// normal, `povstream_freesurface_glyph_length` long (default 1 cell) with base radius
// `povstream_freesurface_glyph_radius` (default 0.2), both declarable before Globals.inc.
std::string freesurface_glyphs_inc(std::uint64_t frame, double iso,
                                   const std::vector<std::array<double, 3>>& points,
                                   const std::vector<std::array<float, 3>>& normals);

// The same include in parts, for points written in different places: head + every part's cones (in point
// order) + tail. `glyphs` is the count of cones of all parts together.
std::string freesurface_glyph_cones(const std::vector<std::array<double, 3>>& points,
                                    const std::vector<std::array<float, 3>>& normals, std::size_t& count);
std::string freesurface_glyphs_head(std::uint64_t frame, double iso, std::size_t glyphs);
std::string freesurface_glyphs_tail(std::size_t glyphs);

}  // namespace povstream::scene
