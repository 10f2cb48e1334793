// Globals.inc: the scene composition (report Sec. 3.1 and Listings 6 and 8).
#include <string>

#include "povstream/scene/scene_writer.hpp"
#include "sdl_util.hpp"

namespace povstream::scene {

namespace {

using detail::cells_text;
using detail::frame_expr;
using detail::pov_box_corners;

std::string id_str(int v) {
  return std::to_string(v);
}

// A name in a line comment: a line break (or any control character) would end the comment and make the
// rest of the name SDL.
std::string comment_text(const std::string& s) {
  std::string out = s;
  for (char& c : out)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  return out;
}

std::string resource_include(const config::Resource& r) {
  // A standard include's name is the user's, as written between quotes (escapes kept): the server refuses
  // names that are not plain relative paths before it writes a scene (server/src/decode.cpp, check_run).
  if (r.standard) return "#include \"" + r.file + "\"\n";
  return "#include \"" + resource_path(r.index) + "\" // " + comment_text(r.file) + "\n";
}

const char* kBanner =
    "/////////////////////////////////////////////////////////////////////\n"
    "// density fields..\n"
    "/////////////////////////////////////////////////////////////////////\n";

}  // namespace

std::string densfield_section(const config::PovrayConfig& cfg, const config::DensFieldSpec& df) {
  const std::string id = id_str(df.id);
  const std::string densfield = "densfield" + id;
  const std::string interp = densfield + "_interpolation";
  std::string t;
  t += "/****************************************************\n";
  t += " * densfield " + id + " from " + cells_text(df.box) + "\n";
  t += " * field id: " + df.field + ", range: " + pov_number(df.range_lo) + ".." + pov_number(df.range_hi) +
       "\n";
  t += " ****************************************************/\n\n";

  // The report spells the variable densfield<id>_interpolation (text, Listing 6) and
  // densfunction<id>_interpolation (Listing 8): the former wins, the latter is honoured as an alias.
  t += "#ifndef (" + interp + ")\n";
  t += "   #ifdef (densfunction" + id + "_interpolation)\n";
  t += "      #declare " + interp + " = densfunction" + id + "_interpolation;\n";
  t += "   #else\n";
  // The default is the DensField's `interpolation`, the one its df3s carry the halo for.
  t += "      #declare " + interp + "=" + id_str(df.interpolation) +
       "; // per patch interpolation of field values\n";
  t += "   #end\n";
  t += "#end\n";

  // The include that defines densfunction<id>(x,y,z). Layout patches: the frame's own include, since
  // the set of patches may change between frames (an old frame keeps its layout); it is checked first so
  // that a frame that was not written stops POV-Ray with a message naming frame and file.
  if (cfg.layout == config::Layout::Patches) {
    const std::string file = "concat(\"dat/DensField" + id + "_\", " + frame_expr() + ", \".inc\")";
    t += "#if (!file_exists(" + file + "))\n";
    t += "   #error concat(\"povstream: DensField " + id + " (" + df.field + "): frame \", " + frame_expr() +
         ", \" is not available, missing file dat/DensField" + id + "_\", " + frame_expr() +
         ", \".inc\\n\")\n";
    t += "#end\n";
    t += "#include " + file + "\n";
  } else {
    t += "#include concat(\"" + densfield_inc_path_seamless(df.id) + "\")\n";
  }
  const std::string sum = "densfunction" + id + "(x,y,z)";

  // A function (not a density{}): the vis type's macro evaluates it as dens(x,y,z), and POV-Ray rejects
  // a density there.
  t += "\n#declare " + densfield + " = function{\n";
  t += "      // global access function for density values\n";
  t += "      " + sum + "\n";
  t += "}\n\n";

  if (df.box.empty()) {
    t += "// the DensField's box is empty: no object\n";
  } else {
    // The box stands 1e-6 cell inside its cells on every side. POV-Ray's density pattern is 0 at exactly 1
    // of its cube (pattern.cpp tests Ex < 1.0) and a ray meets a face a rounding error to either side of
    // it, so on the cells' own box a pigment look, which POV-Ray evaluates on the box's surface, reads 0
    // on the upper faces and speckles on the others. Inset, every point of the surface lies in a cell, the
    // look's function costs no more per sample, and no picture can show the difference.
    t += "box{" + pov_box_corners(df.box, "1e-6") + "\n";
    t += detail::densfield_look(cfg, df, densfield);
    t += "}\n";
  }

  t += "#declare " + df.field + id + "=function{\n";
  t += "   // this function returns the original field value at a given position\n";
  t += "   // note: set " + interp + " value for a smooth function!\n";
  t += "   " + pov_number(df.range_lo) + " + (" + sum + ")*" + pov_number(df.range_hi - df.range_lo) + "\n";
  t += "}\n";
  return t;
}

std::string densfields_section(const config::PovrayConfig& cfg) {
  if (cfg.densfields.empty()) return "";
  std::string t = kBanner;
  t += "// DensFields (Sec. 5): densfield<id>(x,y,z) is the density 0..1 of DensField <id>, and\n";
  t += "// FIELD_<NAME><id>(x,y,z) = fmin + densfield<id>(x,y,z)*(fmax-fmin) the original value.\n";
  t += "// densfield<id>_interpolation (0 none, 1 trilinear, 2 tricubic) defaults to the DensField's\n";
  t += "// `interpolation`, which the df3s are written for; declare it before including this file to lower "
       "it.\n";
  t += "// Either way each cell's value sits at its centre. The data layout of this output is `";
  t += cfg.layout == config::Layout::Patches ? "patches" : "seamless";
  t += "`:\n";
  t += "//   seamless (default): one df3 per DensField and frame, stitched from all ranks,\n";
  t += "//     dat/DensField<id>_<frame>.df3; dat/DensField<id>.inc defines densfunction<id>(x,y,z).\n";
  t += "//     Interpolation is smooth across the whole DensField.\n";
  t += "//   patches (the report's): one df3 per rank, patch and frame,\n";
  t += "//     dat/<pid>/DensField<id>Patch<n>_<frame>.df3; dat/DensField<id>_<frame>.inc defines the "
       "frame's\n";
  t +=
      "//     densfunction<id>process<pid>(x,y,z), the sum over that rank's patches, and densfunction<id>,\n";
  t += "//     the sum over the ranks. POV-Ray interpolates per df3, not across patch borders.\n";
  for (const auto& df : cfg.densfields) {
    t += "\n";
    t += densfield_section(cfg, df);
  }
  return t;
}

std::string globals_inc(const config::PovrayConfig& cfg) {
  return compose_globals_inc(cfg, {densfields_section(cfg)});
}

std::string compose_globals_inc(const config::PovrayConfig& cfg, const std::vector<std::string>& sections) {
  std::string t;
  t +=
      "// Globals.inc: the scene of povstream's output (waLBerla POV-Ray report, Sec. 3). Every Cam<N>.pov\n";
  t += "// includes it. Written by the povstream server from the povray block, once per run: whatever "
       "changes\n";
  t += "// between frames is in files of their frame, selected by timestep.\n";
  t += "//\n";
  t += "// Frame: 'timestep' selects the written time step (0, 1, 2, ...), by default frame_number, e.g.\n";
  t += "//   povray Declare=timestep=12 +ICam0.pov\n";
  t += "// Photons: the vis types' photons blocks count only with povstream_photons 1 (the default);\n";
  t += "//   povray Declare=povstream_photons=0 renders without them (povstream render --photons off).\n";
  t += "// Coordinates: waLBerla <x,y,z> is POV-Ray <x,z,y>; lattice cell i covers [i-1, i].\n";
  t += "//\n";
  t += "// Resources are included before the sections of the kinds of data, those marked `append;` at the "
       "end.\n";
  t += "\n";
  t += "#ifndef (timestep)\n";
  t += "   #declare timestep = frame_number;\n";
  t += "#end\n";
  // Before the resources, which may test it too.
  t += "#ifndef (povstream_photons)\n";
  t += "   #declare povstream_photons = 1;\n";
  t += "#end\n";

  bool leading = false, appended = false;
  for (const auto& r : cfg.resources) (r.append ? appended : leading) = true;
  if (leading) {
    t += "\n";
    t += "/////////////////////////////////////////////////////////////////////\n";
    t += "// resources..\n";
    t += "/////////////////////////////////////////////////////////////////////\n";
    for (const auto& r : cfg.resources)
      if (!r.append) t += resource_include(r);
  }

  for (const auto& section : sections) {
    if (section.empty()) continue;
    t += "\n";
    t += section;
  }

  t += "\n";
  t += overlay_section(cfg);

  if (appended) {
    // `append;` resources use the functions declared above (e.g. Listing 9's isosurface of FIELD_DENS1).
    t += "\n";
    t += "/////////////////////////////////////////////////////////////////////\n";
    t += "// appended resources..\n";
    t += "/////////////////////////////////////////////////////////////////////\n";
    for (const auto& r : cfg.resources)
      if (r.append) t += resource_include(r);
  }
  return t;
}

namespace detail {

namespace {
// True if text starts with the keyword followed by '{' (e.g. "texture { ... }"): then it is used verbatim.
bool starts_with_block(const std::string& text, const std::string& keyword) {
  if (text.compare(0, keyword.size(), keyword) != 0) return false;
  const auto i = text.find_first_not_of(" \t\r\n", keyword.size());
  return i != std::string::npos && text[i] == '{';
}

std::string wrap(const std::string& keyword, const std::string& text) {
  if (starts_with_block(text, keyword)) return "   " + text + "\n";
  return "   " + keyword + " {\n      " + text + "\n   }\n";
}

std::string on_off(bool b) {
  return b ? "on" : "off";
}

}  // namespace

// The object modifiers of a DensField's box (and its legend's bar): the visualization type, or the report's
// default.
std::string densfield_look(const config::PovrayConfig& cfg, const config::DensFieldSpec& df,
                           const std::string& densfield) {
  const config::VisType* vt = nullptr;
  if (df.povvistype) {
    const auto it = cfg.vistypes.find(*df.povvistype);
    if (it != cfg.vistypes.end()) vt = &it->second;
  }
  std::string t;
  if (!vt) {
    // Sec. 5.2: a colour-mapped interior, 0 transparent (no emission), 0.33 blue, 1 red.
    if (df.povvistype)
      t += "   // povvistype " + id_str(*df.povvistype) + " is not defined: the default visualization\n";
    t += "   texture { pigment { rgbt 1 } }\n";
    t += "   interior {\n";
    t += "      media {\n";
    t += "         emission 1\n";
    t += "         density {\n";
    t += "            function { " + densfield + "(x,y,z) }\n";
    t += "            color_map { [0 rgb 0] [0.33 rgb <0,0,1>] [1 rgb <1,0,0>] }\n";
    t += "         }\n";
    t += "      }\n";
    t += "   }\n";
    t += "   hollow\n";
    return t;
  }
  return t + vis_type_modifiers(*vt, densfield);
}

std::string vis_type_modifiers(const config::VisType& vt, const std::string& macro_argument) {
  std::string t;
  if (!vt.texture.empty()) t += wrap("texture", vt.texture);
  if (!vt.interior.empty()) t += wrap("interior", vt.interior);
  if (!vt.macro.empty()) t += "   " + vt.macro + "(" + macro_argument + ")\n";
  if (vt.hollow) t += "   hollow\n";
  if (vt.no_shadow) t += "   no_shadow\n";
  if (vt.photons) {
    // Only with povstream_photons (every render declares it, Globals.inc defaults it to 1): POV-Ray shoots
    // photons only at targets, so without this block the resources' photon map costs nothing.
    const auto& p = *vt.photons;
    t += "   #if (povstream_photons)\n";
    t += "   photons {";
    if (p.target) t += " target";
    t += " reflection " + on_off(p.reflection) + " refraction " + on_off(p.refraction) + " collect " +
         on_off(p.collect) + " }\n";
    t += "   #end\n";
  }
  return t;
}

}  // namespace detail

}  // namespace povstream::scene
