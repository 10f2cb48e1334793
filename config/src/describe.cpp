// The summary `povstream check FILE` prints: what was understood, in the units the scene will use, so
// a user can compare it with what they meant before a long simulation runs.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "povstream/config/povray_config.hpp"

namespace povstream::config {

namespace {

constexpr int kLabel = 13;  // width of the label column

std::string num(double x) {
  if (std::isfinite(x) && x == std::round(x) && std::fabs(x) < 1e15) {
    std::ostringstream o;
    o << static_cast<long long>(x);
    return o.str();
  }
  std::ostringstream o;
  o.precision(6);
  o << x;
  return o.str();
}

std::string vec(const Vec3& v) {
  return "<" + num(v.x) + "," + num(v.y) + "," + num(v.z) + ">";
}

std::string pad(std::string s, std::size_t width) {
  if (s.size() < width) s.append(width - s.size(), ' ');
  return s;
}

class Writer {
 public:
  void heading(const std::string& title) {
    if (!out_.str().empty()) out_ << "\n";
    out_ << title << "\n";
  }
  // "  label        value"; continuation lines of a multi-line value (inline POV-Ray text) stay in the
  // value column.
  void row(const std::string& label, const std::string& value) {
    out_ << "  " << pad(label, kLabel);
    for (char c : value) {
      out_ << c;
      if (c == '\n') out_ << std::string(2 + kLabel, ' ');
    }
    out_ << "\n";
  }
  // A line of its own, for tables wider than the label column.
  void line(const std::string& text) { out_ << "  " << text << "\n"; }
  std::string str() const { return out_.str(); }

 private:
  std::ostringstream out_;
};

std::string line_of(const SourceLocation& where) {
  return "line " + std::to_string(where.line);
}

// The solver blocks this project ships, and what checks them: povstream check cannot, since the server
// does not link the solvers (docs/ARCHITECTURE.md), but it can say where to turn.
std::string not_checked(const Block& b, const std::string& file) {
  const std::string head = "block `" + b.name + "` at " + b.where.str() + ": not checked by povstream check";
  if (canonical_name(b.name) == "lbm")
    return head + " (the solver's own block; `lbm-mini --check " + file + "` checks it)";
  return head + " (left to the solver)";
}

void describe_povray(Writer& w, const PovrayConfig& c) {
  w.row("spacing", c.spacing == 1 ? "1 (every time step)"
                                  : num(c.spacing) + " (every " + num(c.spacing) + " time steps)");
  w.row("filename", c.filename.empty() ? "(not set)" : c.filename);
  w.row("server", c.server.empty() ? "(not set)" : c.server);
  const bool drop = c.queue_policy == QueuePolicy::Drop;
  w.row("queue", std::string(drop ? "drop" : "block") + ", " + num(c.queue_mb) + " MB per rank" +
                     (drop ? "" : ", block timeout " + num(c.block_timeout_s) + " s") + ", close timeout " +
                     num(c.close_timeout_s) + " s");
  w.row("layout", c.layout == Layout::Seamless ? "seamless" : "patches");
  w.row("stamp", !c.stamp ? "off" : c.dt ? "step and time (dt " + num(*c.dt) + " s)" : "step");
}

// A box's cells, and the axes not given (the whole domain along them).
void box_rows(Writer& w, const CellBox& box, const std::array<bool, 3>& whole_axis) {
  const auto s = box.size();
  w.row("cells", box.str() + "   " + num(s[0]) + " x " + num(s[1]) + " x " + num(s[2]) + " = " +
                     num(static_cast<double>(box.cells())) + " cells");
  std::string whole;
  for (int a = 0; a < 3; ++a)
    if (whole_axis[a]) whole += (whole.empty() ? "" : ", ") + std::string(1, "xyz"[a]);
  if (!whole.empty()) w.row("not given", whole + ": the full extent of the domain is used");
}

void describe_densfield(Writer& w, const DensFieldSpec& d) {
  w.heading("DensField " + num(d.id) + " (" + line_of(d.where) + ")");
  w.row("field", d.field);
  box_rows(w, d.box, d.whole_axis);
  w.row("range", num(d.range_lo) + ".." + num(d.range_hi));
  w.row("precision", num(d.precision) + (d.precision == 1 ? " byte" : " bytes") + " per voxel");
  static const char* const kInterp[] = {"0 (none: each cell's value fills the cell)",
                                        "1 (trilinear between cell centres)",
                                        "2 (tricubic between cell centres)"};
  w.row("interpolate", kInterp[d.interpolation]);
  if (d.halo() > 0)
    w.row("shipped", d.shipped.str() + " = " + num(static_cast<double>(d.shipped.cells())) +
                         " cells: " + num(d.halo()) + " more cell layer" + (d.halo() > 1 ? "s" : "") +
                         " around the box for the interpolation, within the domain");
  w.row("vis type", d.povvistype ? num(*d.povvistype) : "(default color-mapped interior)");
  w.row("legend", d.legend ? d.legend_label() + (d.unit.empty() ? "" : " (" + d.unit + ")") : "off");
}

void describe_vectorfield(Writer& w, const VectorFieldSpec& v) {
  w.heading("VectorField " + num(v.id) + " (" + line_of(v.where) + ")");
  w.row("field", v.field + " (3 components)");
  box_rows(w, v.box, v.whole_axis);
  const auto n = v.samples();
  w.row("samples", "every " + num(v.stride) + (v.stride == 1 ? " cell" : " cells") + ": " + num(n[0]) +
                       " x " + num(n[1]) + " x " + num(n[2]) + " = " +
                       num(static_cast<double>(v.sample_box().cells())) + " samples of 3 values");
  w.row("range", num(v.range_lo) + ".." + num(v.range_hi) + " (|v| the colour map spans)");
  w.row("vis type", v.povvistype ? num(*v.povvistype) : "(the colour map by |v|)");
  if (v.glyphs)
    w.row("glyphs", "a cone per sample, " + num(v.glyphs->scale) + " cells long per unit of |v|, radius " +
                        num(v.glyphs->radius));
  if (v.streamlines) {
    const auto& l = *v.streamlines;
    static const char* const kDir[] = {"forward", "backward", "both ways"};
    w.row("streamlines",
          num(static_cast<double>(l.seeds.size())) + " seeds, RK4 steps of " + num(l.step) +
              " cells, up to " + num(l.length) + " cells " + kDir[static_cast<int>(l.direction)] +
              ", tubes of radius " + num(l.radius) +
              "; a line ends at the box, at a wall (a sample of 3 zeros) or where |v| <= " + num(l.stop));
    std::string seeds;
    for (std::size_t i = 0; i < l.seeds.size() && i < 4; ++i) seeds += (i ? " " : "") + vec(l.seeds[i]);
    if (l.seeds.size() > 4) seeds += " ...";
    w.row("seeds", seeds);
  }
}

// "256 (needs a u16 or u32 flag field)": the flag field types that can carry a value when a u8 one cannot
// (put_flags refuses the narrower ones).
std::string flag_label(std::uint32_t value) {
  return num(value) +
         (value > 0xffu ? " (needs a " + std::string(flag_types_that_hold(value)) + " flag field)" : "");
}

// How the bits of a flag are found: an integer is used as it is, a name comes from the solver at run time.
std::string flag_value_text(const CellFlagSpec& f, const std::string& field) {
  if (f.name.empty()) return "value " + flag_label(f.value);
  return "value " + f.name + ": resolved from the solver's names for the flags of " + field +
         " at run time (povstream_name_flag), falling back to " +
         (f.value ? "the built-in value " + flag_label(f.value)
                  : std::string("no built-in value (an error)")) +
         " if the solver names none";
}

void describe_cellfield(Writer& w, const CellFieldSpec& c) {
  w.heading("CellField " + num(c.id) + " (" + line_of(c.where) + ")");
  w.row("flag field", c.field);
  box_rows(w, c.box, c.whole_axis);
  w.row("merge", c.merge ? "on (cells merged into large boxes)" : "off (one box per cell)");
  for (std::size_t i = 0; i < c.flags.size(); ++i) {
    const CellFlagSpec& f = c.flags[i];
    w.row("flag " + num(static_cast<double>(i)),
          flag_value_text(f, c.field) + ": cells whose flags contain these bits, vis type " +
              (f.povvistype ? num(*f.povvistype) : "(default grey)") + (f.wireframe ? ", wireframe" : "") +
              " (" + line_of(f.where) + ")");
  }
}

void describe_freesurface(Writer& w, const FreeSurfaceSpec& f) {
  w.heading("freesurface (" + line_of(f.where) + ")");
  if (f.smoothsurface)
    w.row("mode", "mesh: one welded triangle mesh where the fill level crosses " + num(*f.smoothsurface) +
                      " (smoothsurface), per frame dat/FreeSurface_<frame>.inc");
  else
    w.row("mode",
          "glyphs: surface points (fill level 0.5) with their normals as small cones (no "
          "smoothsurface), per frame dat/FreeSurface_<frame>.inc");
  w.row("vis type", f.povvistype ? num(*f.povvistype) : "(default: a light blue texture)");
  if (f.smoothsurface)
    w.row("digits", f.digits ? num(*f.digits) + " decimals of the mesh's coordinates and normals"
                             : "(default: the mesher's)");
  if (f.simplify > 0)
    w.row("simplify",
          "within " + num(f.simplify) + " cells of the marching-cubes surface (quadric edge collapse)");
}

void describe_vistype(Writer& w, const VisType& v) {
  w.heading("PovVisType " + num(v.id) + " (" + line_of(v.where) + ")");
  if (!v.texture.empty()) w.row("texture", v.texture);
  if (!v.interior.empty()) w.row("interior", v.interior);
  if (!v.macro.empty()) w.row("macro", v.macro);
  std::string options;
  auto add = [&](bool on, const char* name) {
    if (on) options += (options.empty() ? "" : ", ") + std::string(name);
  };
  add(v.hollow, "hollow");
  add(v.no_shadow, "no_shadow");
  add(v.track, "track");
  add(v.force, "force");
  if (!options.empty()) w.row("options", options);
  if (v.photons) {
    std::string p;
    auto addp = [&](bool on, const char* name) {
      if (on) p += (p.empty() ? "" : ", ") + std::string(name);
    };
    addp(v.photons->collect, "collect");
    addp(v.photons->target, "target");
    addp(v.photons->reflection, "reflection");
    addp(v.photons->refraction, "refraction");
    w.row("photons", p.empty() ? "(none)" : p);
  }
}

void describe_camera(Writer& w, const Camera& cam) {
  w.heading("camera " + num(cam.id) + " (" + line_of(cam.where) + ") -> Cam" + num(cam.id) + ".pov");
  w.row("position", vec(cam.position));
  w.row("lookAt", cam.follow
                      ? "object" + std::to_string(*cam.follow) + "_position (follows object " +
                            std::to_string(*cam.follow) + "; before it is known " + vec(cam.look_at) + ")"
                      : vec(cam.look_at));
  if (cam.sky) w.row("sky", vec(*cam.sky));
  if (cam.angle) w.row("angle", num(*cam.angle) + " degrees");
  for (const PointLight& p : cam.point_lights)
    w.row("pointlight", "at " + vec(p.position) + ", rgb " + vec(p.color));
  for (const AreaLight& a : cam.area_lights) {
    std::string s = "at " + vec(a.position) + ", axes " + vec(a.lowerleft) + " and " + vec(a.topright) +
                    ", " + num(a.sample_x) + " x " + num(a.sample_y) + " samples";
    if (a.fade_distance) s += ", fade distance " + num(*a.fade_distance);
    if (a.fade_power) s += ", fade power " + num(*a.fade_power);
    w.row("arealight", s + ", rgb " + vec(a.color));
  }
}

void describe_resources(Writer& w, const std::vector<Resource>& resources) {
  w.heading("resources");
  if (resources.empty()) {
    w.line("(none)");
    return;
  }
  auto what_of = [](const Resource& r) {
    return (r.standard ? std::string("POV-Ray standard include")
                       : "user file -> res/resource" + num(r.index) + ".inc") +
           (r.append ? ", appended" : "");
  };
  std::size_t width = 0, what_width = 34;
  for (const Resource& r : resources) {
    width = std::max(width, r.file.size() + (r.standard ? 2 : 0));
    what_width = std::max(what_width, what_of(r).size() + 2);
  }
  for (const Resource& r : resources) {
    const std::string name = r.standard ? "\"" + r.file + "\"" : r.file;
    w.line(pad(name, width + 2) + pad(what_of(r), what_width) + line_of(r.where));
    if (!r.lookup.empty()) w.line("  " + r.lookup);
  }
}

}  // namespace

std::string describe(const ParameterFile& file, const PovrayConfig& c, const Domain& d) {
  Writer w;
  w.heading("povray configuration of " + file.path());
  w.row("domain", d.known() ? num(d.cells[0]) + " x " + num(d.cells[1]) + " x " + num(d.cells[2]) +
                                  " cells, dx " + num(d.dx) +
                                  (d.where.line > 0 ? " (from `" + d.key + "` at " + d.where.str() + ")" : "")
                            : "(unknown)");
  std::size_t width = 0;
  for (const Block& b : file.root().blocks) width = std::max(width, b.name.size());
  bool first = true;
  for (const Block& b : file.root().blocks) {
    const bool pov = canonical_name(b.name) == "povray" || canonical_name(b.name) == "freesurface";
    w.row(first ? "blocks" : "",
          pad(b.name, width + 2) + pad(line_of(b.where), 10) + (pov ? "" : "(not checked: see below)"));
    first = false;
  }

  w.heading("povray");
  describe_povray(w, c);
  for (const DensFieldSpec& df : c.densfields) describe_densfield(w, df);
  for (const CellFieldSpec& cf : c.cellfields) describe_cellfield(w, cf);
  for (const VectorFieldSpec& vf : c.vectorfields) describe_vectorfield(w, vf);
  if (c.freesurface) describe_freesurface(w, *c.freesurface);
  for (const auto& [id, v] : c.vistypes) describe_vistype(w, v);
  if (c.cameras.empty()) {
    w.heading("cameras");
    w.row("(none)", "no Cam<N>.pov will be written; nothing will be rendered");
  }
  for (const Camera& cam : c.cameras) describe_camera(w, cam);
  describe_resources(w, c.resources);
  bool any_unchecked = false;
  for (const Block& b : file.root().blocks) {
    if (canonical_name(b.name) == "povray" || canonical_name(b.name) == "freesurface") continue;
    if (!any_unchecked) w.heading("not checked");
    any_unchecked = true;
    w.line(not_checked(b, file.path()));
  }
  if (!c.warnings.empty()) {
    w.heading("warnings");
    for (const std::string& warning : c.warnings) w.line(warning);
  }
  std::string s = w.str();
  // Rows with an empty value leave trailing spaces from the label padding.
  std::string out;
  std::istringstream lines(s);
  for (std::string line; std::getline(lines, line);) {
    while (!line.empty() && line.back() == ' ') line.pop_back();
    out += line + "\n";
  }
  return out;
}

}  // namespace povstream::config
