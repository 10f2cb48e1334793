#include <algorithm>
#include <charconv>
#include <cmath>

#include "povstream/scene/scene_writer.hpp"
#include "povstream/scene/vectorfield.hpp"
#include "sdl_util.hpp"

namespace povstream::scene {
namespace {

using detail::frame_expr;

// Points of one sphere_sweep piece: a piece has one colour, so a line changes colour every this many
// points; few enough for the colour to follow the speed, enough that POV-Ray's object count stays small.
constexpr std::size_t kPiecePoints = 16;

// Viridis (perceptually uniform, readable in grey and by colour-blind readers) at 5 stops: its sRGB values
// 0.267 0.005 0.329, 0.229 0.322 0.546, 0.128 0.567 0.551, 0.369 0.789 0.383, 0.993 0.906 0.144, given as
// the linear light they stand for, so that a picture (assumed_gamma 1, written as sRGB) shows them; the
// `srgb` keyword would say the same but fails in a scene that includes Globals.inc before its assumed_gamma.
const char* kColourMap =
    "color_map { [0 rgb <0.0579, 0.0004, 0.0884>] [0.25 rgb <0.0429, 0.0846, 0.2591>] "
    "[0.5 rgb <0.0149, 0.2814, 0.2643>] [0.75 rgb <0.1122, 0.5854, 0.1213>] [1 rgb <0.9841, 0.7993, 0.0183>] "
    "}";

std::string name(const config::VectorFieldSpec& vf) {
  return "vectorfield" + std::to_string(vf.id);
}

std::string look(const config::PovrayConfig& cfg, const config::VectorFieldSpec& vf) {
  if (vf.povvistype) {
    const auto it = cfg.vistypes.find(*vf.povvistype);
    if (it != cfg.vistypes.end()) return detail::vis_type_modifiers(it->second, "function { s }");
  }
  return "   texture { " + name(vf) + "_pigment(s) finish { ambient 0.15 diffuse 0.85 } }\n";
}

// Shortest text that reads back as the same double.
void put_number(std::string& s, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  s.append(buf, r.ptr);
}

// waLBerla (x, y, z) -> POV-Ray <x, z, y>
void put_point(std::string& s, const std::array<double, 3>& p) {
  s += '<';
  put_number(s, p[0]);
  s += ", ";
  put_number(s, p[2]);
  s += ", ";
  put_number(s, p[1]);
  s += '>';
}

// The speed as the look's argument: 0 at fmin, 1 at fmax, clamped (a glyph beyond fmax has fmax's colour).
double fraction(const config::VectorFieldSpec& vf, double speed) {
  const double f = (speed - vf.range_lo) / (vf.range_hi - vf.range_lo);
  return std::isfinite(f) ? std::clamp(f, 0.0, 1.0) : 0.0;
}

void put_look(std::string& s, const config::VectorFieldSpec& vf, double speed) {
  s += " " + name(vf) + "_look(";
  char buf[16];
  const auto r = std::to_chars(buf, buf + sizeof buf, fraction(vf, speed), std::chars_format::fixed, 4);
  s.append(buf, r.ptr);
  s += ")";
}

std::size_t glyphs(const config::VectorFieldSpec& vf, const VectorGrid& g, std::string& body) {
  const auto& gl = *vf.glyphs;
  std::size_t n = 0;
  for (int k = 0; k < g.n[2]; ++k)
    for (int j = 0; j < g.n[1]; ++j)
      for (int i = 0; i < g.n[0]; ++i) {
        if (g.solid(i, j, k)) continue;
        const double* v = &g.values[3 * (i + static_cast<std::size_t>(g.n[0]) *
                                                 (j + static_cast<std::size_t>(g.n[1]) * k))];
        const double speed = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        const double half = 0.5 * gl.scale * speed;
        // No direction, or too short to see: no glyph (a cone of zero length is a POV-Ray error).
        if (!std::isfinite(speed) || speed <= vf.range_lo || !(half > 1e-6)) continue;
        const std::array<double, 3> c{g.origin[0] + g.spacing * i, g.origin[1] + g.spacing * j,
                                      g.origin[2] + g.spacing * k};
        std::array<double, 3> a, b;
        for (int d = 0; d < 3; ++d) {
          a[d] = c[d] - half * v[d] / speed;
          b[d] = c[d] + half * v[d] / speed;
        }
        body += "   cone { ";
        put_point(body, a);
        body += ", ";
        put_number(body, gl.radius);
        body += ", ";
        put_point(body, b);
        body += ", 0";
        put_look(body, vf, speed);
        body += " }\n";
        ++n;
      }
  return n;
}

// One line as sphere_sweep pieces of at most kPiecePoints points, consecutive pieces sharing a point.
// Points closer than 1e-6 cells to the previous one are left out: POV-Ray's sweep of two coincident
// spheres has no direction.
std::size_t tubes(const config::VectorFieldSpec& vf, const Streamline& l, std::string& body) {
  std::vector<std::size_t> keep;
  for (std::size_t i = 0; i < l.points.size(); ++i) {
    if (!keep.empty()) {
      const auto& p = l.points[keep.back()];
      const auto& q = l.points[i];
      const double dx = q[0] - p[0], dy = q[1] - p[1], dz = q[2] - p[2];
      if (dx * dx + dy * dy + dz * dz < 1e-12) continue;
    }
    keep.push_back(i);
  }
  if (keep.size() < 2) return 0;
  const double r = vf.streamlines->radius;
  for (std::size_t first = 0; first + 1 < keep.size(); first += kPiecePoints - 1) {
    const std::size_t last = std::min(first + kPiecePoints - 1, keep.size() - 1);
    double speed = 0;
    for (std::size_t i = first; i <= last; ++i) speed += l.speed[keep[i]];
    speed /= static_cast<double>(last - first + 1);
    body += "   sphere_sweep { linear_spline " + std::to_string(last - first + 1);
    for (std::size_t i = first; i <= last; ++i) {
      body += ", ";
      put_point(body, l.points[keep[i]]);
      body += ", ";
      put_number(body, r);
    }
    put_look(body, vf, speed);
    body += " }\n";
  }
  return keep.size();
}

}  // namespace

std::string vectorfield_frame_path(int id, std::uint64_t frame) {
  return "dat/VectorField" + std::to_string(id) + "_" + std::to_string(frame) + ".inc";
}

std::string vectorfields_section(const config::PovrayConfig& cfg) {
  if (cfg.vectorfields.empty()) return "";
  std::string t =
      "/////////////////////////////////////////////////////////////////////\n"
      "// VectorFields..\n"
      "/////////////////////////////////////////////////////////////////////\n"
      "// povray Declare=povstream_vectorfields=0 draws none of them.\n"
      "#ifndef (povstream_vectorfields)\n   #declare povstream_vectorfields = 1;\n#end\n";
  for (const auto& vf : cfg.vectorfields) {
    const std::string n = name(vf);
    t += "\n// VectorField " + std::to_string(vf.id) + " (line " + std::to_string(vf.where.line) +
         "): " + vf.field + " sampled every " + std::to_string(vf.stride) + " cell(s) of " +
         detail::cells_text(vf.box) + "; " + (vf.glyphs ? std::string("glyphs") : std::string()) +
         (vf.glyphs && vf.streamlines ? " and " : "") +
         (vf.streamlines ? std::to_string(vf.streamlines->seeds.size()) + " streamlines" : std::string()) +
         ". " + n + "_look(s) is the look at speed s (0 at " + pov_number(vf.range_lo) + ", 1 at " +
         pov_number(vf.range_hi) + "; " + n +
         "_pigment(s) its colour map): define it before including this "
         "file for another look.\n";
    t += "#macro " + n + "_pigment(s) pigment { function { s } " + kColourMap + " } #end\n";
    t += "#ifndef (" + n + "_look)\n#macro " + n + "_look(s)\n" + look(cfg, vf) + "#end\n#end\n";
    const std::string file =
        "concat(\"dat/VectorField" + std::to_string(vf.id) + "_\", " + frame_expr() + ", \".inc\")";
    t += "#if (!file_exists(" + file + "))\n";
    t += "   #error concat(\"povstream: VectorField " + std::to_string(vf.id) + ": frame \", " +
         frame_expr() + ", \" is not available, missing file dat/VectorField" + std::to_string(vf.id) +
         "_\", " + frame_expr() + ", \".inc\\n\")\n";
    t += "#end\n";
    t += "#include " + file + "\n";
    t += "#if (povstream_vectorfields & (" + n + "_glyphs + " + n + "_lines > 0))\n";
    t += "   object { " + n + " }\n";
    t += "#end\n";
  }
  return t;
}

std::string vectorfield_frame_inc(const config::VectorFieldSpec& vf, std::uint64_t frame,
                                  const VectorGrid& grid, const std::vector<Streamline>& lines,
                                  VectorFieldSummary* summary) {
  const std::string n = name(vf);
  VectorFieldSummary s;
  std::string body;
  if (vf.glyphs) s.glyphs = glyphs(vf, grid, body);
  if (vf.streamlines) {
    for (std::size_t i = 0; i < lines.size(); ++i) {
      const Streamline& l = lines[i];
      const std::size_t points = tubes(vf, l, body);
      if (points == 0) continue;
      ++s.lines;
      s.points += points;
    }
  }
  std::string t = "// povstream: VectorField " + std::to_string(vf.id) + " (" + vf.field + ") of frame " +
                  std::to_string(frame) + ": " + std::to_string(s.glyphs) + " glyphs, " +
                  std::to_string(s.lines) + " streamlines of " + std::to_string(s.points) + " points\n";
  if (vf.streamlines) {
    // Why each end stopped; a direction not integrated ends at its seed.
    using D = config::VectorFieldSpec::Direction;
    const D dir = vf.streamlines->direction;
    for (std::size_t i = 0; i < lines.size(); ++i) {
      const Streamline& l = lines[i];
      const std::string back = dir == D::Forward ? "seed" : stop_name(l.backward_stop);
      const std::string fwd = dir == D::Backward ? "seed" : stop_name(l.forward_stop);
      t += "//   line " + std::to_string(i) + ": " + std::to_string(l.points.size()) + " points, ends: " +
           (l.points.empty() ? std::string("none (its seed is outside the box or in a wall)")
                             : back + " and " + fwd) +
           "\n";
    }
  }
  t += "#declare " + n + "_glyphs = " + std::to_string(s.glyphs) + ";\n";
  t += "#declare " + n + "_lines = " + std::to_string(s.lines) + ";\n";
  // A union of one object is valid; of none it is not (hence the counts above).
  if (s.glyphs + s.lines > 0) t += "#declare " + n + " = union {\n" + body + "}\n";
  if (summary) *summary = s;
  return t;
}

}  // namespace povstream::scene
