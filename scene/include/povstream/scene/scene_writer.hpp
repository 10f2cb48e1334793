#pragma once
// Writers of the report's output tree (Sec. 3 and 5):
//   Globals.inc                              global declarations and scene composition (static over a run)
//   Cam<N>.pov                               a camera with its lights; includes Globals.inc
//   res/resource<N>.inc                      user resources (their contents came over the wire)
//   dat/DensField<id>_<f>.inc                layout `patches`: frame f's patches,
//   densfunction<id>process<pid>
//                                            per rank and densfunction<id>(x,y,z) their sum
//   dat/<pid>/DensField<id>Patch<n>_<f>.df3  layout `patches`: one df3 per rank, patch and frame
//   dat/DensField<id>.inc                    layout `seamless`: densfunction<id>(x,y,z)
//   dat/DensField<id>_<f>.df3                layout `seamless`: one df3 stitched from all ranks
//   dat/Frame_<f>.inc                        frame f's solver time step (the stamp's)
//   png/                                     rendered images
// Whatever can change between frames lives in a file of its frame, selected by `timestep`: rendering an
// old frame after newer ones were written shows that frame's data and layout.
// Coordinates: waLBerla <x,y,z> is POV-Ray <x,z,y>; cell i covers [i-1, i]. The df3 files keep
// waLBerla's axis order (x fastest, then y, then z); the access functions swap the axes.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "povstream/config/povray_config.hpp"

namespace povstream::scene {

// Where each rank's patches of each DensField lie in one frame (layout `patches`); may change between
// frames. patches[densfield id][pid] = boxes, index = patch number.
using PatchMap = std::map<int, std::map<int, std::vector<config::CellBox>>>;
using ProcessPatches = std::map<int, std::vector<config::CellBox>>;  // one DensField's: pid -> boxes

// The scene text generators: pure functions of the configuration (and of a frame's patches).
// Globals.inc with its DensField sections.
std::string globals_inc(const config::PovrayConfig& cfg);
// Globals.inc from sections written by the kinds of data (each static over a run), placed in order
// after the leading resources and before the appended ones.
std::string compose_globals_inc(const config::PovrayConfig& cfg, const std::vector<std::string>& sections);
// The DensFields' part of Globals.inc: the banner and one section per DensField ("" without DensFields).
std::string densfields_section(const config::PovrayConfig& cfg);
std::string densfield_section(const config::PovrayConfig& cfg,
                              const config::DensFieldSpec& df);  // one DensField's section of Globals.inc
// Layout `patches`: frame `frame`'s include of a DensField, dat/DensField<id>_<frame>.inc.
std::string densfield_frame_inc(const config::DensFieldSpec& df, const ProcessPatches& patches,
                                std::uint64_t frame);
// The part of it for one process: densfunction<id>process<pid>(x,y,z), the sum of its patches.
std::string densfield_inc_patches(const config::DensFieldSpec& df, int pid,
                                  const std::vector<config::CellBox>& boxes);
std::string densfield_inc_seamless(const config::DensFieldSpec& df);
std::string camera_pov(const config::PovrayConfig& cfg, const config::Camera& cam);
// The overlay (docs/SCENE.md, "Legends and the frame stamp"): its macros and DensField legends in Globals.inc,
// and a camera's call of them, at the end of its Cam<N>.pov.
std::string overlay_section(const config::PovrayConfig& cfg);
std::string camera_overlay(const config::PovrayConfig& cfg, const config::Camera& cam);
// dat/Frame_<frame>.inc: the solver's time step of a frame (povstream_step), for the stamp.
std::string frame_inc(std::uint64_t frame, std::int64_t step);
std::string frame_inc_path(std::uint64_t frame);

// File names relative to the output directory.
std::string df3_path_patch(int densfield, int pid, int patch, std::uint64_t frame);
std::string df3_path_seamless(int densfield, std::uint64_t frame);
std::string densfield_frame_inc_path(int densfield, std::uint64_t frame);  // layout patches
std::string densfield_inc_path_seamless(int densfield);
std::string resource_path(int index);
std::string camera_path(int id);
std::string globals_inc_path();  // "Globals.inc"

// Writes text to dir/relative atomically, creating directories; no-op if the content is unchanged.
void write_text_atomic(const std::string& dir, const std::string& relative, const std::string& text);

// waLBerla lattice point -> POV-Ray "<x, z, y>" text; numbers printed with up to 15 significant digits.
std::string pov_vector(const config::Vec3& v);
std::string pov_number(double v);  // throws std::invalid_argument for NaN and infinities
// A colour: "<r, g, b>" (no axis swap).
std::string pov_color(const config::Vec3& rgb);
// A POV-Ray string literal of text: "..." with quotes and backslashes escaped.
std::string pov_string(const std::string& text);

}  // namespace povstream::scene
