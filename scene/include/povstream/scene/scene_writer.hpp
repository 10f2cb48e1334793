#pragma once
// Writers of the report's output tree (Sec. 3 and 5):
//   Globals.inc                              global declarations and scene composition
//   Cam<N>.pov                               a camera with its lights; includes Globals.inc
//   res/resource<N>.inc                      user resources (their contents came over the wire)
//   dat/<pid>/DensField<id>.inc              layout `patches`: densfunction<id>process<pid>(x,y,z)
//   dat/<pid>/DensField<id>Patch<n>_<f>.df3  layout `patches`: one df3 per rank, patch and frame
//   dat/DensField<id>.inc                    layout `seamless`: densfunction<id>(x,y,z)
//   dat/DensField<id>_<f>.df3                layout `seamless`: one df3 stitched from all ranks
//   png/                                     rendered images
// Coordinates: waLBerla <x,y,z> is POV-Ray <x,z,y>; cell i covers [i-1, i]. The df3 files keep
// waLBerla's axis order (x fastest, then y, then z); the access functions swap the axes.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "povstream/config/povray_config.hpp"

namespace povstream::scene {

// Where each rank's patches of each DensField lie (layout `patches`); stable over a run.
// patches[densfield id][pid] = boxes, index = patch number.
using PatchMap = std::map<int, std::map<int, std::vector<config::CellBox>>>;

// The scene text generators: pure functions of the configuration (and the patch map).
std::string globals_inc(const config::PovrayConfig& cfg, const PatchMap& patches);
std::string densfield_section(const config::PovrayConfig& cfg, const config::DensFieldSpec& df,
                              const PatchMap& patches);  // one DensField's section of Globals.inc
std::string densfield_inc_patches(const config::DensFieldSpec& df, int pid,
                                  const std::vector<config::CellBox>& boxes);
std::string densfield_inc_seamless(const config::DensFieldSpec& df);
std::string camera_pov(const config::PovrayConfig& cfg, const config::Camera& cam);

// File names relative to the output directory.
std::string df3_path_patch(int densfield, int pid, int patch, std::uint64_t frame);
std::string df3_path_seamless(int densfield, std::uint64_t frame);
std::string densfield_inc_path_patch(int densfield, int pid);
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

}  // namespace povstream::scene
