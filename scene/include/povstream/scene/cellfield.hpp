#pragma once
// CellFields (report Sec. 6): the cells of a flag field that carry a flag, drawn as boxes.
//
// One box per cell (the report) does not scale: a porous medium of 941x941x45 cells at 40 % solid is
// 15.7 M boxes. The builder merges the selected cells into few large boxes and leaves out the cells no
// ray can reach, where that cannot change the picture:
//   - opaque vis types (no interior, no macro, no photons, an inline texture without transparency, or
//     the default grey): the objects form an opaque union, whose picture is its outer surface only.
//     Faces between selected cells are never seen, so cells merge into boxes, and cells enclosed on
//     all six sides by selected cells (of the same flag, inside the box) are left out.
//   - any other vis type (transparent, refracting, media, photons, a texture given by name whose
//     transparency the server cannot see): every face of every cell may show, so each cell stays one
//     box and none is left out, exactly as the report draws them.
// `merge off;` keeps one box per cell for every vis type. The wireframe is always every selected cell's
// edges, each once (an edge inside a merged box or between enclosed cells still appears).
// Coordinates: waLBerla <x,y,z> is POV-Ray <x,z,y>; cell i covers [i-1, i].
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "povstream/config/povray_config.hpp"

namespace povstream::scene {

struct CellBuildOptions {
  bool merge = true;        // merge cells into large boxes (false: one box per cell)
  bool cull_hidden = true;  // leave out cells enclosed on all six sides by selected cells
  bool wireframe = false;   // (used by the SDL writer: draw the cells' edges)
};

struct CellGeometry {
  std::vector<config::CellBox> boxes;  // global cells, inclusive, as DensField boxes
  std::size_t cells = 0;               // selected cells
  std::size_t hidden = 0;              // selected cells left out (no ray can reach them)
};

// mask: box.cells() 0/1 bytes, x fastest; returns the boxes to draw. Every selected cell that is not
// enclosed is covered; boxes cover selected cells only. Merged boxes may overlap (exact for the opaque
// union they are drawn as); one box per cell (merge false) does not.
CellGeometry build_cell_geometry(const std::uint8_t* mask, const config::CellBox& box,
                                 const CellBuildOptions& o);

// A cell edge: from lattice point `from` one unit along `axis` (0 x, 1 y, 2 z), in global lattice
// coordinates (cell i covers [i-1, i], so the box's corner lo is the point lo - 1).
struct CellEdge {
  std::array<int, 3> from;
  int axis = 0;
  bool operator==(const CellEdge& o) const { return from == o.from && axis == o.axis; }
  bool operator<(const CellEdge& o) const { return axis != o.axis ? axis < o.axis : from < o.from; }
};
// Every edge of every selected cell, each once, ordered by axis, then z, y, x.
std::vector<CellEdge> cell_edges(const std::uint8_t* mask, const config::CellBox& box);

// Whether the flag's vis type is known to be opaque (see above): then merging and culling are exact.
bool cellflag_opaque(const config::PovrayConfig& cfg, const config::CellFlagSpec& flag);
// How the server builds a flag's geometry: merging and culling for opaque vis types unless `merge off`.
CellBuildOptions cell_build_options(const config::PovrayConfig& cfg, const config::CellFieldSpec& cf,
                                    std::size_t flag);

// The SDL of one flag's objects (part of the frame's include); mask: the wireframe's edges.
std::string cellfield_frame_inc(const config::CellFieldSpec& cf, std::size_t flag, const CellGeometry& g,
                                const std::uint8_t* mask, const config::CellBox& box);
// The declarations a flag's objects use (its look, the wire radius and look), without the include of
// the frame: Globals.inc's CellField section starts with them, `povstream cells` writes them too.
std::string cellfield_declarations(const config::PovrayConfig& cfg, const config::CellFieldSpec& cf);
// The CellField's section of Globals.inc: its declarations and the include of the frame's objects,
// dat/CellField<id>_<frame>.inc selected by timestep (an error naming the file if it is missing).
std::string cellfield_section(const config::PovrayConfig& cfg, const config::CellFieldSpec& cf);
// Every CellField's section under one banner ("" without CellFields).
std::string cellfields_section(const config::PovrayConfig& cfg);

// The frame's include, dat/CellField<id>_<frame>.inc, and in layout patches each rank's,
// dat/<pid>/CellField<id>_<frame>.inc (the frame's include then includes those of its ranks).
std::string cellfield_frame_inc_path(int cellfield, std::uint64_t frame);
std::string cellfield_rank_inc_path(int cellfield, int pid, std::uint64_t frame);
// Names the SDL uses: the flag's look macro and the wireframe's radius and look.
std::string cellfield_look_macro(int cellfield, std::size_t flag);  // "cellfield0_flag1_look"
std::string cellfield_wire_radius(int cellfield);                   // "cellfield0_wire_radius"
std::string cellfield_wire_look(int cellfield);                     // "cellfield0_wire_look"

}  // namespace povstream::scene
