// The access-function includes of a DensField: dat/DensField<id>_<frame>.inc, one per frame (layout
// patches: the set of patches may change between frames), and dat/DensField<id>.inc (layout seamless:
// one volume per frame, the same function for every frame).
//
// A patch's df3 is read by `function { pattern { density_file df3 FILE interpolate N } }`, which is 0
// outside the unit cube [0,1)^3; the patch function is called with the world point mapped into the
// patch's cube, so an access function is the plain sum of its patches. Each include checks that its df3
// files exist for the selected frame (`timestep`) and stops with an #error naming frame and file.
#include <string>

#include "povstream/scene/scene_writer.hpp"
#include "sdl_util.hpp"

namespace povstream::scene {

namespace {

using detail::cells_text;
using detail::frame_expr;
using detail::unit_cube_call;

std::string id_str(int v) {
  return std::to_string(v);
}

// The df3 of one patch: the file name for the frame, its existence check and the pattern function.
// `file_prefix` is the df3 path up to the frame number, e.g. "dat/0/DensField0Patch0_".
std::string patch_function(const config::DensFieldSpec& df, const std::string& label,
                           const std::string& function, const std::string& file_prefix,
                           const config::CellBox& box) {
  const auto s = box.size();
  const std::string var = "povstream_df3_file";
  std::string t;
  t += "// " + label + "cells " + cells_text(box) + ": " + id_str(s[0]) + "x" + id_str(s[1]) + "x" +
       id_str(s[2]) + " voxels\n";
  t += "#local " + var + " = concat(\"" + file_prefix + "\", " + frame_expr() + ", \".df3\");\n";
  t += "#if (!file_exists(" + var + "))\n";
  t += "   #error concat(\"povstream: DensField " + id_str(df.id) + " (" + df.field + "): frame \", " +
       frame_expr() + ", \" is not available, missing file \", " + var + ", \"\\n\")\n";
  t += "#end\n";
  t += "#declare " + function + " = function{ pattern{ density_file df3 " + var + " interpolate densfield" +
       id_str(df.id) + "_interpolation } }\n";
  return t;
}

std::string file_header(const config::DensFieldSpec& df, const std::string& what) {
  std::string t;
  t += "// DensField " + id_str(df.id) + " (" + df.field + ", range " + pov_number(df.range_lo) + ".." +
       pov_number(df.range_hi) + ", " + id_str(df.precision) + "-byte voxels): " + what + "\n";
  t += "// Written by povstream; included by Globals.inc, which declares timestep and densfield" +
       id_str(df.id) + "_interpolation.\n";
  t += "// A df3 keeps waLBerla's axis order (x fastest, then y, then z): the POV-Ray point <x,y,z>\n";
  t += "// is looked up at <x, z, y> in the patch's unit cube. Outside [0,1)^3 a pattern is 0, so the\n";
  t += "// patches of a sum do not overlap.\n\n";
  return t;
}

}  // namespace

std::string densfield_inc_patches(const config::DensFieldSpec& df, int pid,
                                  const std::vector<config::CellBox>& boxes) {
  const std::string fn = "densfunction" + id_str(df.id) + "process" + id_str(pid);
  std::string t = "// process " + id_str(pid) + ": " + fn + "(x,y,z), the sum of its " +
                  id_str(int(boxes.size())) + " patch(es)\n";
  std::string sum;
  for (std::size_t n = 0; n < boxes.size(); ++n) {
    if (boxes[n].empty()) continue;
    const std::string pf = fn + "patch" + std::to_string(n);
    const std::string prefix =
        "dat/" + id_str(pid) + "/DensField" + id_str(df.id) + "Patch" + std::to_string(n) + "_";
    t += patch_function(df, "patch " + std::to_string(n) + ", ", pf, prefix, boxes[n]);
    t += "\n";
    sum += (sum.empty() ? "   " : "\n + ") + unit_cube_call(pf, boxes[n]);
  }
  if (sum.empty()) sum = "   0 // no patches";
  t += "#declare " + fn + " = function{\n" + sum + "\n}\n";
  return t;
}

std::string densfield_frame_inc(const config::DensFieldSpec& df, const ProcessPatches& patches,
                                std::uint64_t frame) {
  const std::string fn = "densfunction" + id_str(df.id);
  std::string t =
      file_header(df, "frame " + std::to_string(frame) + ", layout patches: the access function " + fn +
                          "(x,y,z), the sum over the processes that hold a part of it.");
  std::string sum;
  for (const auto& [pid, boxes] : patches) {
    bool any = false;
    for (const auto& b : boxes) any = any || !b.empty();
    if (!any) continue;
    t += densfield_inc_patches(df, pid, boxes);
    t += "\n";
    sum += (sum.empty() ? "" : "+") + (fn + "process" + id_str(pid) + "(x,y,z)");
  }
  if (sum.empty()) sum = "0 // no patch of this DensField arrived for this frame";
  t += "#declare " + fn + " = function{\n   " + sum + "\n}\n";
  return t;
}

std::string densfield_inc_seamless(const config::DensFieldSpec& df) {
  const std::string fn = "densfunction" + id_str(df.id);
  std::string t =
      file_header(df, "the access function " + fn + "(x,y,z) of the df3 stitched from all ranks.");
  if (df.box.empty()) {
    t += "#declare " + fn + " = function{ 0 } // empty DensField box\n";
    return t;
  }
  const std::string pf = fn + "patch";
  t += patch_function(df, "", pf, "dat/DensField" + id_str(df.id) + "_", df.box);
  t += "\n#declare " + fn + " = function{\n   " + unit_cube_call(pf, df.box) + "\n}\n";
  return t;
}

}  // namespace povstream::scene
