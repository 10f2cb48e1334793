// The access-function includes of a DensField: dat/DensField<id>_<frame>.inc, one per frame (layout
// patches: the set of patches may change between frames), and dat/DensField<id>.inc (layout seamless:
// one volume per frame, the same function for every frame).
//
// A patch's df3 is read by `function { pattern { density_file df3 FILE interpolate N } }`, which is 0
// outside the unit cube [0,1)^3; the patch function is called with the world point mapped into the
// patch's cube, so an access function is the plain sum of its patches. Each include checks that its df3
// files exist for the selected frame (`timestep`) and stops with an #error naming frame and file.
//
// Interpolation (the DensField's `interpolation`, h = 1 trilinear, 2 tricubic): POV-Ray's interpolating
// lookup puts voxel n of S at n/S of the cube (the non-interpolating one fills [n/S, (n+1)/S)) and wraps
// around at the faces. So each df3 then holds its cells plus h layers around them (real neighbour values,
// the boundary cell repeated beyond the domain's walls), the lookup is shifted by half a voxel when
// densfield<id>_interpolation > 0, so that every cell's value sits at its centre, and the patch function
// counts only inside its own cells: the halo is read by the interpolation, never returned twice.
//
// Tricubic headroom (interpolation 2): the df3 codes of fmin..fmax are 0..T with T below the largest code
// M (df3.hpp: POV-Ray's tricubic overshoot would otherwise wrap around past M), so each patch term is
// multiplied by the decode factor (M/T), written as that ratio of integers: the access function returns
// (f - fmin)/(fmax - fmin) as without headroom. Interpolation 0 and 1 have no factor.
#include <string>

#include "povstream/scene/df3.hpp"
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

std::string shift_name(const config::DensFieldSpec& df) {
  return "povstream_densfield" + id_str(df.id) + "_shift";
}

const char* interpolation_name(int i) {
  return i == 0 ? "none" : i == 1 ? "trilinear" : "tricubic";
}

// The df3s were written for the DensField's interpolation: a higher one would read past their halo and
// wrap around, so it stops POV-Ray with what to change; a lower one works. With a halo, the half-voxel
// shift of the interpolating lookup.
std::string interpolation_guard(const config::DensFieldSpec& df) {
  const std::string var = "densfield" + id_str(df.id) + "_interpolation";
  std::string t;
  t += "#if (" + var + " > " + id_str(df.interpolation) + ")\n";
  t += "   #error concat(\"povstream: DensField " + id_str(df.id) + " (" + df.field +
       ") was written for interpolation " + id_str(df.interpolation) + " (" +
       interpolation_name(df.interpolation) + "); " + var + " \", str(" + var +
       ",0,0), \" needs 'interpolation \", str(" + var + ",0,0), \";' in its DensField block\\n\")\n";
  t += "#end\n";
  if (df.halo() > 0)
    t += "#declare " + shift_name(df) + " = select(" + var +
         ", 0, 0, 0.5); // interpolating: voxel n at the cell centre\n";
  return t + "\n";
}

// " * (M/T)", the decode factor of the DensField's df3 codes (df3.hpp), or "" without headroom.
std::string decode_factor(const config::DensFieldSpec& df) {
  const DecodeFactor f = densfield_decode_factor(df.precision, df.interpolation);
  if (f.identity()) return "";
  return " * (" + std::to_string(f.max_code) + "/" + std::to_string(f.top_code) + ")";
}

// The call of a df3's pattern function for the cells `b` of a DensField with a halo: the df3 covers
// b.grown(h); voxel n lies at (n + shift)/S of the cube when interpolating (shift 0.5), fills
// [n/S, (n+1)/S) otherwise (shift 0); outside b the call counts 0 (the halo belongs to the neighbours).
std::string halo_call(const config::DensFieldSpec& df, const std::string& function,
                      const config::CellBox& b) {
  if (df.halo() == 0) return unit_cube_call(function, b) + decode_factor(df);
  const int h = df.halo();
  const config::CellBox g = b.grown(h);
  const auto s = g.size();
  const std::string shift = shift_name(df);
  // POV-Ray x is waLBerla x, POV-Ray z is waLBerla y, POV-Ray y is waLBerla z.
  auto coord = [&](const char* axis, int a) {
    // Never "x--1": POV-Ray reads that as x - (-1 - shift).
    const int o = g.lo[a] - 1;
    const std::string offset = o > 0 ? "-" + id_str(o) : o < 0 ? "+" + id_str(-o) : "";
    return "(" + std::string(axis) + offset + "-" + shift + ")/" + id_str(s[a]);
  };
  auto inside = [&](const char* axis, int a) {
    return "(" + std::string(axis) + ">=" + id_str(b.lo[a] - 1) + ")*(" + axis + "<" + id_str(b.hi[a]) + ")";
  };
  return function + "(" + coord("x", 0) + ", " + coord("z", 1) + ", " + coord("y", 2) + ")\n     * " +
         inside("x", 0) + "*" + inside("z", 1) + "*" + inside("y", 2) + decode_factor(df);
}

// The df3 of one patch: the file name for the frame, its existence check and the pattern function.
// `file_prefix` is the df3 path up to the frame number, e.g. "dat/0/DensField0Patch0_".
std::string patch_function(const config::DensFieldSpec& df, const std::string& label,
                           const std::string& function, const std::string& file_prefix,
                           const config::CellBox& box) {
  const auto s = box.grown(df.halo()).size();
  const std::string var = "povstream_df3_file";
  std::string t;
  t += "// " + label + "cells " + cells_text(box) + ": " + id_str(s[0]) + "x" + id_str(s[1]) + "x" +
       id_str(s[2]) + " voxels" +
       (df.halo() > 0 ? " (with " + id_str(df.halo()) + " layer(s) around them for the interpolation)" : "") +
       "\n";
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
  if (df.halo() == 0) {
    t += "// is looked up at <x, z, y> in the patch's unit cube. Outside [0,1)^3 a pattern is 0, so the\n";
    t += "// patches of a sum do not overlap.\n\n";
  } else {
    t += "// is looked up at <x, z, y> in the patch's unit cube. Each df3 also holds the " +
         id_str(df.halo()) + " cell layer(s)\n";
    t += "// around its cells that the interpolation reads; a patch counts only inside its own cells, so "
         "the\n";
    t += "// patches of a sum do not overlap. Every cell's value sits at its centre.\n";
    const DecodeFactor f = densfield_decode_factor(df.precision, df.interpolation);
    if (!f.identity())
      t += "// Tricubic headroom: fmax is code " + std::to_string(f.top_code) + " of " +
           std::to_string(f.max_code) +
           ", so that the interpolant never passes the top code (POV-Ray\n"
           "// would wrap it around to 0); each patch term is multiplied by " +
           std::to_string(f.max_code) + "/" + std::to_string(f.top_code) + " to return 0..1 again.\n";
    t += "\n";
  }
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
    sum += (sum.empty() ? "   " : "\n + ") + halo_call(df, pf, boxes[n]);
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
  t += interpolation_guard(df);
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
  t += interpolation_guard(df);
  if (df.box.empty()) {
    t += "#declare " + fn + " = function{ 0 } // empty DensField box\n";
    return t;
  }
  const std::string pf = fn + "patch";
  t += patch_function(df, "", pf, "dat/DensField" + id_str(df.id) + "_", df.box);
  t += "\n#declare " + fn + " = function{\n   " + halo_call(df, pf, df.box) + "\n}\n";
  return t;
}

}  // namespace povstream::scene
