#pragma once
// Internal helpers of the SDL writers.
#include <string>

#include "povstream/config/povray_config.hpp"

namespace povstream::scene::detail {

// "<1,1,25> to <50,50,25>" (the report's header comment of a DensField section).
std::string cells_text(const config::CellBox& b);
// The POV-Ray corners of a cell box: "<x0, z0, y0>, <x1, z1, y1>" with cell i covering [i-1, i]; with an
// inset, "<x0, z0, y0> + inset, <x1, z1, y1> - inset" (the box that far inside its cells on every side).
std::string pov_box_corners(const config::CellBox& b, const std::string& inset = "");
// A call of a unit-cube pattern function with the world point mapped into the box:
// "f(x/50, z/50, (y-24))" -- df3 axes are waLBerla's (x, y, z) = POV-Ray's (x, z, y).
std::string unit_cube_call(const std::string& function, const config::CellBox& b);
// The frame number as SDL text: str(timestep,0,0).
std::string frame_expr();
// The object modifiers of a PovVisType (Listing 2): texture, interior (a text that already starts with its
// keyword and '{' is used verbatim), macro(macro_argument), hollow, no_shadow, photons.
std::string vis_type_modifiers(const config::VisType& vt, const std::string& macro_argument);
// The object modifiers of a DensField's look: its PovVisType's, or the report's default colour-mapped
// media (Sec. 5.2), with `densfield` the density function the look evaluates.
std::string densfield_look(const config::PovrayConfig& cfg, const config::DensFieldSpec& df,
                           const std::string& densfield);

}  // namespace povstream::scene::detail
