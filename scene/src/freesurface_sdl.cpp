#include <charconv>
#include <cmath>

#include "povstream/scene/freesurface.hpp"
#include "povstream/scene/scene_writer.hpp"
#include "sdl_util.hpp"

namespace povstream::scene {
namespace {

using detail::frame_expr;

const char* kDefaultLook = "   texture { pigment { rgb <0.3, 0.5, 0.9> } }\n";

std::string look(const config::PovrayConfig& cfg, const config::FreeSurfaceSpec& fs) {
  if (!fs.povvistype) return kDefaultLook;
  const auto it = cfg.vistypes.find(*fs.povvistype);
  if (it == cfg.vistypes.end())
    return "   // povvistype " + std::to_string(*fs.povvistype) + " is not defined: the default look\n" +
           kDefaultLook;
  // A vis type's macro takes a DensField's function; the free surface has none, so it gets 0.
  return detail::vis_type_modifiers(it->second, "function { 0 }");
}

// Shortest text that reads back as the same float (glyph coordinates need no more).
void put_number(std::string& s, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  s.append(buf, r.ptr);
}

// waLBerla (x, y, z) -> POV-Ray <x, z, y>
void put_point(std::string& s, double x, double y, double z) {
  s += '<';
  put_number(s, x);
  s += ", ";
  put_number(s, z);
  s += ", ";
  put_number(s, y);
  s += '>';
}

std::string header(std::uint64_t frame, double iso) {
  return "// povstream: the free surface of frame " + std::to_string(frame) + " at fill level " +
         pov_number(iso) + "\n";
}

}  // namespace

std::string freesurface_frame_path(std::uint64_t frame) {
  return "dat/FreeSurface_" + std::to_string(frame) + ".inc";
}

std::string freesurface_section(const config::PovrayConfig& cfg) {
  if (!cfg.freesurface) return "";
  const config::FreeSurfaceSpec& fs = *cfg.freesurface;
  std::string t =
      "/////////////////////////////////////////////////////////////////////\n"
      "// free surface..\n"
      "/////////////////////////////////////////////////////////////////////\n\n";
  t += "// freesurface (line " + std::to_string(fs.where.line) + "): ";
  t += fs.glyphs() ? std::string("glyphs, a cone per surface point along its normal (fill level 0.5)")
                   : "one welded mesh2 where the fill level crosses " + pov_number(*fs.smoothsurface);
  if (fs.povvistype) t += ", povvistype " + std::to_string(*fs.povvistype);
  t += "\n#macro povstream_freesurface_look()\n" + look(cfg, fs) + "#end\n";
  if (fs.glyphs()) {
    t += "#ifndef (povstream_freesurface_glyph_length)\n   #declare povstream_freesurface_glyph_length = "
         "1;\n#end\n";
    t += "#ifndef (povstream_freesurface_glyph_radius)\n   #declare povstream_freesurface_glyph_radius = "
         "0.2;\n#end\n";
  }
  const std::string file = "concat(\"dat/FreeSurface_\", " + frame_expr() + ", \".inc\")";
  t += "#if (!file_exists(" + file + "))\n";
  t += "   #error concat(\"povstream: freesurface: frame \", " + frame_expr() +
       ", \" is not available, missing file dat/FreeSurface_\", " + frame_expr() + ", \".inc\\n\")\n";
  t += "#end\n";
  t += "#include " + file + "\n";
  const char* count = fs.glyphs() ? "povstream_freesurface_glyphs" : "povstream_freesurface_triangles";
  t += "#if (" + std::string(count) + " > 0)\n";
  t += "   object { povstream_freesurface povstream_freesurface_look() }\n";
  t += "#end\n";
  return t;
}

std::string freesurface_mesh_head(std::uint64_t frame, double iso, std::size_t triangles,
                                  std::size_t vertices) {
  std::string t = header(frame, iso);
  t += "// " + std::to_string(triangles) + " triangles, " + std::to_string(vertices) + " vertices\n";
  t += "#declare povstream_freesurface_triangles = " + std::to_string(triangles) + ";\n";
  t += "#declare povstream_freesurface =\n";
  return t;
}

std::string freesurface_mesh_inc(std::uint64_t frame, double iso, std::size_t triangles, std::size_t vertices,
                                 std::string_view mesh2) {
  if (triangles == 0 || mesh2.empty()) {
    std::string t = header(frame, iso);
    t += "// the surface is empty: no mesh2 (POV-Ray refuses an empty one)\n";
    t += "#declare povstream_freesurface_triangles = 0;\n";
    return t;
  }
  std::string t = freesurface_mesh_head(frame, iso, triangles, vertices);
  t.append(mesh2.data(), mesh2.size());
  if (t.back() != '\n') t += '\n';
  return t;
}

std::string freesurface_glyph_cones(const std::vector<std::array<double, 3>>& points,
                                    const std::vector<std::array<float, 3>>& normals, std::size_t& count) {
  std::string body;
  body.reserve(points.size() * 96);
  count = 0;
  for (std::size_t i = 0; i < points.size() && i < normals.size(); ++i) {
    const auto& p = points[i];
    const auto& d = normals[i];
    if (!(std::isfinite(d[0]) && std::isfinite(d[1]) && std::isfinite(d[2])) ||
        d[0] * d[0] + d[1] * d[1] + d[2] * d[2] == 0.f)
      continue;  // a point without a direction has no glyph
    body += "   cone { ";
    put_point(body, p[0], p[1], p[2]);
    body += ", povstream_freesurface_glyph_radius, ";
    put_point(body, p[0], p[1], p[2]);
    body += " + povstream_freesurface_glyph_length * ";
    put_point(body, d[0], d[1], d[2]);
    body += ", 0 }\n";
    ++count;
  }
  return body;
}

std::string freesurface_glyphs_head(std::uint64_t frame, double iso, std::size_t glyphs) {
  std::string t = header(frame, iso);
  t += "#declare povstream_freesurface_glyphs = " + std::to_string(glyphs) + ";\n";
  // A union of one object is valid; of none it is not (hence the count above).
  if (glyphs) t += "#declare povstream_freesurface = union {\n";
  return t;
}

std::string freesurface_glyphs_tail(std::size_t glyphs) {
  return glyphs ? "}\n" : "";
}

std::string freesurface_glyphs_inc(std::uint64_t frame, double iso,
                                   const std::vector<std::array<double, 3>>& points,
                                   const std::vector<std::array<float, 3>>& normals) {
  std::size_t n = 0;
  const std::string body = freesurface_glyph_cones(points, normals, n);
  return freesurface_glyphs_head(frame, iso, n) + body + freesurface_glyphs_tail(n);
}

}  // namespace povstream::scene
