// The SDL of CellFields: Globals.inc's CellField section and the frame's objects (report Sec. 6).
#include <charconv>
#include <string>

#include "povstream/scene/cellfield.hpp"
#include "povstream/scene/scene_writer.hpp"
#include "sdl_util.hpp"

namespace povstream::scene {

namespace {

using detail::cells_text;
using detail::frame_expr;

const config::VisType* vis_type(const config::PovrayConfig& cfg, const config::CellFlagSpec& f) {
  if (!f.povvistype) return nullptr;
  const auto it = cfg.vistypes.find(*f.povvistype);
  return it == cfg.vistypes.end() ? nullptr : &it->second;
}

bool contains_word(const std::string& text, const char* word) {
  return text.find(word) != std::string::npos;
}

const char* kDefaultLook = "   texture { pigment { rgb <0.6, 0.6, 0.6> } }\n";

// The object modifiers of a flag's objects: its vis type (Listing 2), or the default grey.
std::string look(const config::PovrayConfig& cfg, const config::CellFlagSpec& f) {
  const config::VisType* vt = vis_type(cfg, f);
  std::string t;
  if (!vt) {
    if (f.povvistype)
      t += "   // povvistype " + std::to_string(*f.povvistype) + " is not defined: the default grey\n";
    return t + kDefaultLook;
  }
  // A vis type's macro takes a DensField's function; a CellField has none, so it gets 0.
  t += detail::vis_type_modifiers(*vt, "function { 0 }");
  return t;
}

void put_int(std::string& s, int v) {
  char buf[16];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  s.append(buf, r.ptr);
}

// "<x,z,y>" of a lattice point (waLBerla x, y, z).
void put_point(std::string& s, int x, int y, int z) {
  s += '<';
  put_int(s, x);
  s += ',';
  put_int(s, z);
  s += ',';
  put_int(s, y);
  s += '>';
}

std::string id_str(int v) {
  return std::to_string(v);
}

}  // namespace

std::string cellfield_look_macro(int cellfield, std::size_t flag) {
  return "cellfield" + id_str(cellfield) + "_flag" + std::to_string(flag) + "_look";
}
std::string cellfield_wire_radius(int cellfield) {
  return "cellfield" + id_str(cellfield) + "_wire_radius";
}
std::string cellfield_wire_look(int cellfield) {
  return "cellfield" + id_str(cellfield) + "_wire_look";
}

std::string cellfield_frame_inc_path(int cellfield, std::uint64_t frame) {
  return "dat/CellField" + id_str(cellfield) + "_" + std::to_string(frame) + ".inc";
}
std::string cellfield_rank_inc_path(int cellfield, int pid, std::uint64_t frame) {
  return "dat/" + id_str(pid) + "/CellField" + id_str(cellfield) + "_" + std::to_string(frame) + ".inc";
}

bool cellflag_opaque(const config::PovrayConfig& cfg, const config::CellFlagSpec& flag) {
  const config::VisType* vt = vis_type(cfg, flag);
  if (!vt) return true;  // the default grey
  if (!vt->interior.empty() || !vt->macro.empty() || vt->photons) return false;
  if (vt->texture.empty()) return true;  // POV-Ray's default texture: opaque black
  // A texture given by name may be anything (glass.inc's are transparent): only inline text is judged.
  if (vt->texture.find('{') == std::string::npos) return false;
  for (const char* w : {"rgbt", "rgbf", "transmit", "filter"})
    if (contains_word(vt->texture, w)) return false;
  return true;
}

CellBuildOptions cell_build_options(const config::PovrayConfig& cfg, const config::CellFieldSpec& cf,
                                    std::size_t flag) {
  const auto& f = cf.flags.at(flag);
  const bool exact = cf.merge && cellflag_opaque(cfg, f);
  return {exact, exact, f.wireframe};
}

std::string cellfield_frame_inc(const config::CellFieldSpec& cf, std::size_t flag, const CellGeometry& g,
                                const std::uint8_t* mask, const config::CellBox& box) {
  const auto& f = cf.flags.at(flag);
  const std::string macro = cellfield_look_macro(cf.id, flag);
  std::string s;
  s += "// CellField " + id_str(cf.id) + " flag " + std::to_string(flag) + " (value " + f.value_text() +
       ") in " + cells_text(box) + ": " + std::to_string(g.cells) + " cells as " +
       std::to_string(g.boxes.size()) + " boxes";
  if (g.hidden) s += ", " + std::to_string(g.hidden) + " enclosed cells left out";
  s += "\n";
  s.reserve(s.size() + g.boxes.size() * 32 + 64);
  if (!g.boxes.empty()) {
    s += g.boxes.size() == 1 ? "object {\n" : "union {\n";
    for (const auto& b : g.boxes) {
      s += "box{";
      put_point(s, b.lo[0] - 1, b.lo[1] - 1, b.lo[2] - 1);
      s += ',';
      put_point(s, b.hi[0], b.hi[1], b.hi[2]);
      s += "}\n";
    }
    s += "   " + macro + "()\n}\n";
  }
  if (f.wireframe && mask) {
    const std::vector<CellEdge> edges = cell_edges(mask, box);
    s += "// wireframe: " + std::to_string(edges.size()) + " cell edges\n";
    if (!edges.empty()) {
      const std::string radius = cellfield_wire_radius(cf.id);
      s.reserve(s.size() + edges.size() * (44 + radius.size()));
      s += edges.size() == 1 ? "object {\n" : "union {\n";
      for (const auto& e : edges) {
        auto to = e.from;
        ++to[e.axis];
        s += "cylinder{";
        put_point(s, e.from[0], e.from[1], e.from[2]);
        s += ',';
        put_point(s, to[0], to[1], to[2]);
        s += ',' + radius + "}\n";
      }
      s += "   " + cellfield_wire_look(cf.id) + "()\n}\n";
    }
  }
  return s;
}

std::string cellfield_declarations(const config::PovrayConfig& cfg, const config::CellFieldSpec& cf) {
  const std::string id = id_str(cf.id);
  std::string t;
  t += "/****************************************************\n";
  t += " * cellfield " + id + " from " + cells_text(cf.box) + "\n";
  for (std::size_t i = 0; i < cf.flags.size(); ++i) {
    const auto& f = cf.flags[i];
    const CellBuildOptions o = cell_build_options(cfg, cf, i);
    t += " * flag " + std::to_string(i) + ": value " + f.value_text();
    if (f.povvistype) t += ", povvistype " + std::to_string(*f.povvistype);
    if (f.wireframe) t += ", wireframe";
    t += o.merge
             ? ": merged boxes, enclosed cells left out (opaque)"
             : (cf.merge ? ": one box per cell (the vis type may show inner faces)" : ": one box per cell");
    t += "\n";
  }
  t += " ****************************************************/\n";
  for (std::size_t i = 0; i < cf.flags.size(); ++i) {
    t += "#macro " + cellfield_look_macro(cf.id, i) + "()\n";
    t += look(cfg, cf.flags[i]);
    t += "#end\n";
  }
  bool wire = false;
  for (const auto& f : cf.flags) wire = wire || f.wireframe;
  if (wire) {
    // Declared only if not yet: a scene may set its own before including Globals.inc.
    const std::string r = cellfield_wire_radius(cf.id), l = cellfield_wire_look(cf.id);
    t += "#ifndef (" + r + ")\n   #declare " + r + " = 0.05;\n#end\n";
    t += "#macro " + l + "()\n   texture { pigment { rgb 0 } }\n#end\n";
  }
  return t;
}

std::string cellfield_section(const config::PovrayConfig& cfg, const config::CellFieldSpec& cf) {
  const std::string id = id_str(cf.id);
  std::string t = cellfield_declarations(cfg, cf);
  const std::string file = "concat(\"dat/CellField" + id + "_\", " + frame_expr() + ", \".inc\")";
  t += "#if (!file_exists(" + file + "))\n";
  t += "   #error concat(\"povstream: CellField " + id + ": frame \", " + frame_expr() +
       ", \" is not available, missing file dat/CellField" + id + "_\", " + frame_expr() + ", \".inc\\n\")\n";
  t += "#end\n";
  t += "#include " + file + "\n";
  return t;
}

std::string cellfields_section(const config::PovrayConfig& cfg) {
  if (cfg.cellfields.empty()) return "";
  std::string t =
      "/////////////////////////////////////////////////////////////////////\n"
      "// cell fields..\n"
      "/////////////////////////////////////////////////////////////////////\n";
  for (const auto& cf : cfg.cellfields) {
    t += "\n";
    t += cellfield_section(cfg, cf);
  }
  return t;
}

}  // namespace povstream::scene
