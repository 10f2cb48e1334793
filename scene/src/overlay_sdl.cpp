// The picture's overlay: a colour legend per DensField and the frame's stamp (its time step, and its
// physical time when `dt` is given), drawn in each camera's screen space (docs/SCENE.md, "Legends and the
// frame stamp").
//
// Globals.inc gets the macros (overlay_section); each Cam<N>.pov calls them after its camera with its own
// location, look-at point, sky and field of view (camera_overlay), so that positions and sizes are
// fractions of that camera's picture whatever its aspect ratio. Everything is drawn just in front of the
// camera, in the plane at 2 % of the distance to the look-at point, lit by nothing (emission), casting no
// shadow and seen in no reflection.
//
// A legend is the DensField's own look applied to a ramp over its range: the bar carries the same texture,
// interior and macro as the DensField's box, with the macro's density function replaced by one that is 0
// at the bar's bottom and 1 at its top. The ramp depends on the screen row only (it is constant along each
// camera ray), so a pigment and a media look both show it. For media, whose colour grows with the length
// of the ray inside the volume, the bar is a shell between two spheres around the camera, so that every
// ray crosses the same length: the DensField's box's depth along the line of sight through its centre.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "povstream/scene/scene_writer.hpp"
#include "sdl_util.hpp"

namespace povstream::scene {

namespace {

std::string id_str(int v) {
  return std::to_string(v);
}

// The geometry every legend and the stamp share: the camera's screen, the side the legends go to, and
// text. Sizes are fractions of the picture's height (h); a legend's slot is povstream_ov_slot h wide.
const char* kOverlayMacros = R"(// The camera's screen: povstream_overlay_camera sets the basis; the screen point (SX, SY), each in
// 0..1 from the bottom left corner, lies at povstream_ov_at(SX, SY) in the overlay's plane.
#macro povstream_overlay_camera(Location, LookAt, Sky, HalfWidth, DomainMax, Legends)
   #declare povstream_ov_C = Location;
   #declare povstream_ov_D = vnormalize(LookAt - Location);
   // A sky along the line of sight: POV-Ray warns and keeps its right vector, x.
   #if (vlength(vcross(Sky, povstream_ov_D)) > 1e-9 * vlength(Sky))
      #declare povstream_ov_R = vnormalize(vcross(Sky, povstream_ov_D));
   #else
      #declare povstream_ov_R = vnormalize(x - vdot(x, povstream_ov_D) * povstream_ov_D);
   #end
   #declare povstream_ov_U = vcross(povstream_ov_D, povstream_ov_R);
   #declare povstream_ov_aspect = image_width / image_height;
   #declare povstream_ov_tw = HalfWidth;                       // half the picture's width at distance 1
   #declare povstream_ov_th = HalfWidth / povstream_ov_aspect;  // and half its height
   #declare povstream_ov_dist = 0.02 * vlength(LookAt - Location);
   #declare povstream_ov_slot = 0.24;  // a legend's width, in picture heights
   // The legends go to the side of the picture that the domain leaves free: its projection's extent.
   #local Lo = 2; #local Hi = -1;
   #local I = 0;
   #while (I < 8)
      #local P = <mod(I, 2) * DomainMax.x, mod(div(I, 2), 2) * DomainMax.y, div(I, 4) * DomainMax.z>;
      #local Depth = vdot(P - Location, povstream_ov_D);
      #if (Depth > 0)
         #local SX = (vdot(P - Location, povstream_ov_R) / Depth / povstream_ov_tw + 1) / 2;
         #local Lo = min(Lo, SX); #local Hi = max(Hi, SX);
      #end
      #local I = I + 1;
   #end
   #local Need = (Legends * povstream_ov_slot + 0.02) / povstream_ov_aspect;
   // Neither side free: the right, over part of the domain (docs/SCENE.md).
   #declare povstream_ov_left = (1 - Hi < Need & Lo >= Need);
#end

#macro povstream_ov_at(SX, SY)
   (povstream_ov_C + povstream_ov_dist * (povstream_ov_D + (2 * SX - 1) * povstream_ov_tw * povstream_ov_R
                                         + (2 * SY - 1) * povstream_ov_th * povstream_ov_U))
#end

// A length in picture heights as a fraction of the width (SX); SY is in picture heights already.
#macro povstream_ov_sx(H) (H / povstream_ov_aspect) #end

// The left edge of legend slot Slot (0 next to the picture's edge), in SX.
#macro povstream_ov_slot_x(Slot)
   (povstream_ov_left ? povstream_ov_sx(0.02 + Slot * povstream_ov_slot)
                      : 1 - povstream_ov_sx(0.02 + (Slot + 1) * povstream_ov_slot))
#end

// Text of height H (picture heights) with its baseline starting at the screen point (SX, SY); Align 0
// left, 0.5 centred, 1 right; at most MaxW picture heights wide (narrowed to fit).
#macro povstream_ov_text(Text, SX, SY, H, Align, MaxW)
   #local T = text { ttf "cyrvetic.ttf" Text 0.01, 0 }
   #local W = max_extent(T).x - min_extent(T).x;
   #local K = H / 0.72;  // a capital is about 0.72 of the font's unit high
   #local K = min(K, MaxW / max(W, 1e-6));
   #local S = K * 2 * povstream_ov_th * povstream_ov_dist;  // one font unit in the overlay's plane
   object { T
      translate <-min_extent(T).x - Align * W, 0, 0>
      scale S
      matrix <povstream_ov_R.x, povstream_ov_R.y, povstream_ov_R.z,
              povstream_ov_U.x, povstream_ov_U.y, povstream_ov_U.z,
              povstream_ov_D.x, povstream_ov_D.y, povstream_ov_D.z, 0, 0, 0>
      translate povstream_ov_at(SX, SY)
      texture { pigment { rgb 1 } finish { emission 1 diffuse 0 ambient 0 specular 0 } }
      no_shadow no_reflection
   }
#end

// The screen rectangle SX0..SX1 x SY0..SY1 as a solid: the part of the shell from the overlay's plane
// to Depth behind it (spheres around the camera: every ray crosses Depth) inside the pyramid of the
// rectangle's edges.
#macro povstream_ov_bar(SX0, SX1, SY0, SY1, Depth)
   #local A0 = (2 * SX0 - 1) * povstream_ov_tw; #local A1 = (2 * SX1 - 1) * povstream_ov_tw;
   #local B0 = (2 * SY0 - 1) * povstream_ov_th; #local B1 = (2 * SY1 - 1) * povstream_ov_th;
   #local Near = povstream_ov_dist * vlength(povstream_ov_D + (A0 + A1) / 2 * povstream_ov_R
                                               + (B0 + B1) / 2 * povstream_ov_U);
   #local NL = vnormalize(vcross(povstream_ov_D + A0 * povstream_ov_R, povstream_ov_U));
   #local NR = vnormalize(vcross(povstream_ov_U, povstream_ov_D + A1 * povstream_ov_R));
   #local NB = vnormalize(vcross(povstream_ov_R, povstream_ov_D + B0 * povstream_ov_U));
   #local NT = vnormalize(vcross(povstream_ov_D + B1 * povstream_ov_U, povstream_ov_R));
   intersection {
      sphere { povstream_ov_C, Near + Depth }
      sphere { povstream_ov_C, Near inverse }
      plane { NL, vdot(NL, povstream_ov_C) }
      plane { NR, vdot(NR, povstream_ov_C) }
      plane { NB, vdot(NB, povstream_ov_C) }
      plane { NT, vdot(NT, povstream_ov_C) }
   }
#end

// The bar's screen rectangle in slot Slot: SX0, SX1, SY0, SY1.
#macro povstream_ov_bar_rect(Slot)
   #local X0 = povstream_ov_slot_x(Slot) + povstream_ov_sx(0.02);
   array[4] { X0, X0 + povstream_ov_sx(0.035), 0.2, 0.8 }
#end

// A function of the point that is the bar's ramp: 0 at its bottom edge SY0, 1 at its top edge SY1, the
// same all along each camera ray.
#macro povstream_ov_ramp(SY0, SY1)
   #local Cx = povstream_ov_C.x; #local Cy = povstream_ov_C.y; #local Cz = povstream_ov_C.z;
   #local Ux = povstream_ov_U.x; #local Uy = povstream_ov_U.y; #local Uz = povstream_ov_U.z;
   #local Dx = povstream_ov_D.x; #local Dy = povstream_ov_D.y; #local Dz = povstream_ov_D.z;
   #local A = (2 * SY0 - 1) * povstream_ov_th; #local B = 2 * (SY1 - SY0) * povstream_ov_th;
   function { min(1, max(0, (((x - Cx) * Ux + (y - Cy) * Uy + (z - Cz) * Uz)
                             / ((x - Cx) * Dx + (y - Cy) * Dy + (z - Cz) * Dz) - A) / B)) }
#end

// The title above legend slot Slot's bar, the values beside its bottom, middle and top, and ticks.
#macro povstream_ov_labels(Slot, Title, V0, V1, V2)
   #local Rect = povstream_ov_bar_rect(Slot);
   #local TX = Rect[1] + povstream_ov_sx(0.012);
   #local MaxW = povstream_ov_slot - 0.08;
   povstream_ov_text(Title, Rect[0], Rect[3] + 0.03, 0.04, 0, povstream_ov_slot - 0.03)
   #local Values = array[3] { V0, V1, V2 }
   #local I = 0;
   #while (I < 3)
      #local SY = Rect[2] + I / 2 * (Rect[3] - Rect[2]);
      povstream_ov_text(Values[I], TX + povstream_ov_sx(0.012), SY - 0.015, 0.03, 0, MaxW)
      object { povstream_ov_bar(Rect[1], TX, SY - 0.002, SY + 0.002, povstream_ov_dist * 0.01)
         texture { pigment { rgb 1 } finish { emission 1 diffuse 0 ambient 0 specular 0 } }
         no_shadow no_reflection
      }
      #local I = I + 1;
   #end
#end

// The frame's stamp in the bottom left corner: its time step (dat/Frame_<frame>.inc), and its physical
// time when the povray block gives dt.
#macro povstream_ov_stamp(Dt)
   #local Text = concat("frame ", str(timestep, 0, 0));
   #ifdef (povstream_step)
      #local Text = concat("step ", str(povstream_step, 0, 0));
      #if (Dt > 0)
         #local T = povstream_step * Dt;
         #local Digits = (T > 0 ? max(0, 3 - floor(log(T))) : 0);
         #local Time = str(T, 0, Digits);
         #while (Digits > 0 & strcmp(substr(Time, strlen(Time), 1), "0") = 0)  // 0.02500 -> 0.025
            #local Time = substr(Time, 1, strlen(Time) - 1);
            #local Digits = Digits - 1;
         #end
         #if (strcmp(substr(Time, strlen(Time), 1), ".") = 0) #local Time = substr(Time, 1, strlen(Time) - 1); #end
         #local Text = concat(Text, "    t = ", Time, " s");
      #end
   #end
   #declare povstream_stamp_text = Text;
   povstream_ov_text(Text, povstream_ov_sx(0.02), 0.025, 0.035, 0, 10)
#end
)";

// "0.0085": a legend's value, with enough decimals to tell its three values apart and no trailing zeros.
std::string value_label(double v, double step) {
  char buf[64];
  const double m = std::max(std::fabs(v), step);
  if (m != 0 && (m < 1e-4 || m >= 1e6)) {
    std::snprintf(buf, sizeof buf, "%.3g", v);
    return buf;
  }
  // A decimal more than the step needs, and up to two more where the value has them (0.0175, not 0.018).
  const int least = std::clamp(int(std::ceil(-std::log10(step))) + 1, 0, 12);
  int decimals = least;
  while (decimals < least + 2 && std::fabs(std::round(v * std::pow(10.0, decimals)) / std::pow(10.0, decimals) - v) >
                                     1e-9 * std::max(std::fabs(v), step))
    ++decimals;
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  std::string s = buf;
  if (s.find('.') != std::string::npos) {
    s.erase(s.find_last_not_of('0') + 1);
    if (s.back() == '.') s.pop_back();
  }
  if (s == "-0") s = "0";
  return s;
}

std::string legend_macro(const config::PovrayConfig& cfg, const config::DensFieldSpec& df) {
  const std::string id = id_str(df.id);
  const double step = (df.range_hi - df.range_lo) / 2;
  std::string title = df.legend_label();
  if (!df.unit.empty()) title += " (" + df.unit + ")";
  std::string t;
  t += "// DensField " + id + " (" + df.field + "): its look applied to a ramp over its range " +
       pov_number(df.range_lo) + ".." + pov_number(df.range_hi) + ", in legend slot Slot; Depth: the\n";
  t += "// length each ray crosses in the bar (for a media look: the box's depth along the camera's line of sight).\n";
  t += "#macro povstream_legend" + id + "(Slot, Depth)\n";
  t += "   #local Rect = povstream_ov_bar_rect(Slot);\n";
  t += "   #local povstream_legend_ramp = povstream_ov_ramp(Rect[2], Rect[3])\n";
  t += "   object { povstream_ov_bar(Rect[0], Rect[1], Rect[2], Rect[3], Depth)\n";
  t += detail::densfield_look(cfg, df, "povstream_legend_ramp");
  t += "      no_shadow no_reflection\n";
  t += "   }\n";
  t += "   povstream_ov_labels(Slot, " + pov_string(title) + ", " +
       pov_string(value_label(df.range_lo, step)) + ", " +
       pov_string(value_label(df.range_lo + step, step)) + ", " + pov_string(value_label(df.range_hi, step)) +
       ")\n";
  t += "#end\n";
  return t;
}

// The length of the line from p through the centre of the DensField's box inside the box.
double depth_along_sight(const config::Vec3& p, const config::CellBox& b) {
  const double lo[3] = {b.lo[0] - 1.0, b.lo[1] - 1.0, b.lo[2] - 1.0};
  const double hi[3] = {double(b.hi[0]), double(b.hi[1]), double(b.hi[2])};
  const double o[3] = {p.x, p.y, p.z};
  double d[3], len = 0;
  for (int a = 0; a < 3; ++a) {
    d[a] = (lo[a] + hi[a]) / 2 - o[a];
    len += d[a] * d[a];
  }
  len = std::sqrt(len);
  if (len == 0) return 1;
  double t0 = -1e300, t1 = 1e300;
  for (int a = 0; a < 3; ++a) {
    const double u = d[a] / len;
    if (u == 0) continue;
    double ta = (lo[a] - o[a]) / u, tb = (hi[a] - o[a]) / u;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return std::max(t1 - std::max(t0, 0.0), 1e-3);
}

}  // namespace

std::string overlay_section(const config::PovrayConfig& cfg) {
  std::string t;
  t += "/////////////////////////////////////////////////////////////////////\n";
  t += "// legends and the frame stamp..\n";
  t += "/////////////////////////////////////////////////////////////////////\n";
  t += "// Each Cam<N>.pov draws them after its camera, in its own screen space. povray Declare=povstream_legends=0\n";
  t += "// (povstream render --legend off) leaves the legends out, Declare=povstream_stamp=0 (--stamp off) the stamp.\n";
  t += "#declare povstream_overlay_macros = 1;  // Cam<N>.pov draws the overlay only with them\n";
  t += "#ifndef (povstream_legends)\n   #declare povstream_legends = 1;\n#end\n";
  t += "#ifndef (povstream_stamp)\n   #declare povstream_stamp = " + std::string(cfg.stamp ? "1" : "0") +
       "; // the povray block's `stamp`\n#end\n";
  // The frame's solver step, for the stamp (written with the frame).
  t += "#if (file_exists(concat(\"dat/Frame_\", " + detail::frame_expr() + ", \".inc\")))\n";
  t += "   #include concat(\"dat/Frame_\", " + detail::frame_expr() + ", \".inc\")\n";
  t += "#end\n\n";
  t += kOverlayMacros;
  for (const auto& df : cfg.densfields)
    if (df.legend && !df.box.empty()) t += "\n" + legend_macro(cfg, df);
  return t;
}

std::string camera_overlay(const config::PovrayConfig& cfg, const config::Camera& cam) {
  std::vector<const config::DensFieldSpec*> legends;
  for (const auto& df : cfg.densfields)
    if (df.legend && !df.box.empty()) legends.push_back(&df);
  std::string t;
  t += "\n// The legends and the frame's stamp in this camera's picture (Globals.inc, \"legends and the frame "
       "stamp\").\n";
  const std::string half_width =
      cam.angle ? "tan(radians(" + pov_number(*cam.angle) + ") / 2)" : "image_width / image_height / 2";
  const config::Vec3 sky = cam.sky ? *cam.sky : config::Vec3{0, 0, 1};  // POV-Ray's default sky is its y
  const config::Vec3 domain{double(cfg.domain[0]), double(cfg.domain[1]), double(cfg.domain[2])};
  t += "#ifdef (povstream_overlay_macros)\n";
  t += "povstream_overlay_camera(" + pov_vector(cam.position) + ", povstream_camera_look_at, " +
       pov_vector(sky) + ", " + half_width + ", " + pov_vector(domain) + ", " +
       "povstream_legends * " + id_str(int(legends.size())) + ")\n";
  t += "#if (povstream_legends)\n";
  for (std::size_t i = 0; i < legends.size(); ++i)
    t += "   povstream_legend" + id_str(legends[i]->id) + "(" + std::to_string(i) + ", " +
         pov_number(depth_along_sight(cam.position, legends[i]->box)) + ")\n";
  t += "#end\n";
  t += "#if (povstream_stamp)\n   povstream_ov_stamp(" + (cfg.dt ? pov_number(*cfg.dt) : std::string("0")) +
       ")\n#end\n";
  t += "#end\n";
  return t;
}

std::string frame_inc_path(std::uint64_t frame) {
  return "dat/Frame_" + std::to_string(frame) + ".inc";
}

std::string frame_inc(std::uint64_t frame, std::int64_t step) {
  return "// Frame " + std::to_string(frame) + " of povstream's output: the solver's time step it shows.\n" +
         "#declare povstream_step = " + std::to_string(step) + ";\n";
}

}  // namespace povstream::scene
