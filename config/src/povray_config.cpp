// Typing of the `povray { ... }` block (report sections 3-5) and the solver's domain block.
#include "povstream/config/povray_config.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <sstream>

#include "excerpt.hpp"
#include "keys.hpp"
#include "lexer.hpp"
#include "povstream/config/curve_keys.hpp"
#include "povstream/config/endpoint.hpp"
#include "vectorfield.hpp"
#include "vocabulary.hpp"

namespace povstream::config {

CellBox CellBox::intersect(const CellBox& o) const {
  CellBox r;
  for (int a = 0; a < 3; ++a) {
    r.lo[a] = std::max(lo[a], o.lo[a]);
    r.hi[a] = std::min(hi[a], o.hi[a]);
  }
  return r;
}

bool CellBox::contains(const CellBox& o) const {
  if (o.empty()) return true;  // as for sets: the empty box lies in every box
  if (empty()) return false;
  for (int a = 0; a < 3; ++a)
    if (o.lo[a] < lo[a] || o.hi[a] > hi[a]) return false;
  return true;
}

CellBox CellBox::grown(int layers) const {
  if (empty()) return *this;
  CellBox r = *this;
  for (int a = 0; a < 3; ++a) {
    r.lo[a] -= layers;
    r.hi[a] += layers;
  }
  return r;
}

std::string CellBox::str() const {
  auto v = [](const std::array<int, 3>& p) {
    return "<" + std::to_string(p[0]) + "," + std::to_string(p[1]) + "," + std::to_string(p[2]) + ">";
  };
  return v(lo) + " to " + v(hi);
}

std::set<std::string> PovrayConfig::fields() const {
  std::set<std::string> out;
  for (const DensFieldSpec& d : densfields) out.insert(d.field);
  for (const CellFieldSpec& c : cellfields) out.insert(c.field);
  for (const VectorFieldSpec& v : vectorfields) out.insert(v.field);
  return out;
}

const char* flag_types_that_hold(std::uint32_t value) {
  if (value <= 0xffu) return "u8, u16 or u32";
  if (value <= 0xffffu) return "u16 or u32";
  return "u32";
}

const std::vector<FlagName>& flag_names() {
  // The report's Listing 10 values (256 solid wall, 512 moving wall) and bits for the rest of a channel.
  static const std::vector<FlagName> names{{"FLUID", 1},      {"NOSLIP", 256},   {"SOLID", 256},
                                           {"OBSTACLE", 256}, {"VELOCITY", 512}, {"MOVING_WALL", 512},
                                           {"INFLOW", 1024},  {"OUTFLOW", 2048}};
  return names;
}

std::uint32_t builtin_flag_value(std::string_view name) {
  const std::string c = canonical_name(name);
  for (const FlagName& f : flag_names())
    if (canonical_name(f.name) == c) return f.value;
  return 0;
}

std::string DensFieldSpec::legend_label() const {
  if (!label.empty()) return label;
  if (field == "FIELD_VELOCITY") return "|u|";
  if (field == "FIELD_DENS" || field == "FIELD_DENSITY") return "density";
  std::string n = field.rfind("FIELD_", 0) == 0 ? field.substr(6) : field;
  for (char& ch : n) ch = ch == '_' ? ' ' : static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return n;
}

std::string CellFlagSpec::value_text() const {
  return name.empty() ? std::to_string(value) : name;
}

std::uint64_t resolve_flag(const CellFlagSpec& f, const std::string& flag_field,
                           const std::vector<SolverFlag>& declared, std::string& error) {
  if (f.name.empty()) return f.value;
  const std::string wanted = canonical_name(f.name);
  std::vector<const char*> names;
  std::string list;
  if (!declared.empty()) {
    for (const SolverFlag& d : declared) {
      if (canonical_name(d.name) == wanted) return d.bits;
      names.push_back(d.name.c_str());
      list += (list.empty() ? "" : ", ") + d.name + " " + std::to_string(d.bits);
    }
    const std::string close = detail::closest_name(f.name, names);
    error = "the solver named no flag '" + f.name + "' in " + flag_field + " (it named " + list + ")" +
            (close.empty() ? "" : "; did you mean '" + close + "'?");
    return 0;
  }
  if (f.value != 0) return f.value;
  for (const FlagName& b : flag_names()) {
    names.push_back(b.name);
    list += (list.empty() ? "" : ", ") + std::string(b.name) + " " + std::to_string(b.value);
  }
  const std::string close = detail::closest_name(f.name, names);
  error = "'" + f.name + "' is no built-in flag name and the solver named no flag of " + flag_field +
          " (built-in: " + list + "; the solver names its flags with povstream_name_flag)" +
          (close.empty() ? "" : "; did you mean '" + close + "'?");
  return 0;
}

namespace {

using detail::bad_value;
using detail::box_axis;
using detail::choice;
using detail::flag;
using detail::in_key;
using detail::integer;
using detail::is_identifier;
using detail::num;
using detail::number;
using detail::required;
using detail::vector;
using detail::Vocabulary;
using detail::word;

const Vocabulary kPovray{
    "povray",
    {"spacing", "filename", "server", "server_key", "client_key", "queue", "queue_mb", "block_timeout",
     "close_timeout", "heartbeat", "server_timeout", "layout", "stamp", "dt"},
    {"camera", "resource", "PovVisType", "DensField", "CellField", "VectorField"}};
const Vocabulary kCamera{"camera", {"position", "lookAt", "sky", "angle"}, {"pointlight", "arealight"}};
const Vocabulary kPointLight{"pointlight", {"position", "rgb"}, {}};
const Vocabulary kAreaLight{
    "arealight",
    {"position", "lowerleft", "topright", "sample_x", "sample_y", "fade_distance", "fade_power", "rgb"},
    {}};
const Vocabulary kResource{"resource", {"file", "append"}, {}};
const Vocabulary kVisType{"PovVisType",
                          {"id", "texture", "interior", "macro", "hollow", "no_shadow", "track", "force"},
                          {"photons"}};
const Vocabulary kPhotons{"photons", {"collect", "target", "reflection", "refraction"}, {}};
const Vocabulary kDensField{
    "DensField",
    {"x", "y", "z", "field", "range", "precision", "interpolation", "povvistype", "legend", "label", "unit"},
    {}};
const Vocabulary kCellField{"CellField", {"x", "y", "z", "field", "merge"}, {"flag"}};
const Vocabulary kCellFlag{"flag", {"value", "povvistype", "wireframe"}, {}};
const Vocabulary kFreeSurface{"freesurface", {"povvistype", "smoothsurface", "digits", "simplify"}, {}};

// `object<id>_position`, the name dat/Objects_<frame>.inc declares (POV-Ray identifiers are
// case-sensitive): the id (any uint64, its decimal digits), else nullopt. Throws ConfigError for an id
// beyond 2^64 - 1, which no object can have.
std::optional<std::uint64_t> followed_object(const Value& look) {
  const std::string& text = look.text;
  const std::string prefix = "object", suffix = "_position";
  if (text.size() <= prefix.size() + suffix.size() || text.compare(0, prefix.size(), prefix) != 0 ||
      text.compare(text.size() - suffix.size(), suffix.size(), suffix) != 0)
    return std::nullopt;
  const std::string digits = text.substr(prefix.size(), text.size() - prefix.size() - suffix.size());
  bool too_large = false;
  const auto id = parse_uint64(digits, &too_large);
  if (too_large)
    throw ConfigError(look.where, "camera 'lookAt " + detail::excerpt(text) +
                                      "': object ids go up to 18446744073709551615 (2^64 - 1)");
  return id;
}

Camera camera(const Block& b, const Domain& d, int id, std::vector<std::string>& warnings) {
  detail::check_vocabulary(b, kCamera, warnings);
  Camera cam;
  cam.id = id;
  cam.where = b.where;
  cam.position = vector(required(b, "position", "where the camera stands"), d, true);
  const Key& look = required(b, "lookAt", "the point the camera looks at");
  if (const auto id = followed_object(look.value)) {
    cam.follow = id;
    cam.look_at = {d.cells[0] / 2.0, d.cells[1] / 2.0, d.cells[2] / 2.0};
  } else {
    cam.look_at = vector(look, d, true);
  }
  if (!cam.follow && cam.look_at == cam.position)
    throw ConfigError(look.value.where, "camera 'lookAt' equals its 'position': no direction to look in");
  if (const Key* k = b.find_key("sky")) {
    cam.sky = vector(*k, d, false);  // a direction, not a place: no unit conversion
    if (*cam.sky == Vec3{}) bad_value(*k, "a non-zero direction");
  }
  if (const Key* k = b.find_key("angle")) {
    cam.angle = number(*k, d);
    if (!(*cam.angle > 0 && *cam.angle < 180)) bad_value(*k, "an angle in degrees between 0 and 180");
  }
  for (const Block& light : b.blocks) {
    if (canonical_name(light.name) == "pointlight") {
      detail::check_vocabulary(light, kPointLight, warnings);
      PointLight p;
      p.position = vector(required(light, "position", "where the light is"), d, true);
      if (const Key* k = light.find_key("rgb")) p.color = vector(*k, d, false);
      cam.point_lights.push_back(p);
    } else {
      detail::check_vocabulary(light, kAreaLight, warnings);
      AreaLight a;
      a.position = vector(required(light, "position", "where the light is"), d, true);
      a.lowerleft = vector(required(light, "lowerleft", "the first axis of the light's rectangle"), d, true);
      a.topright = vector(required(light, "topright", "the second axis of the light's rectangle"), d, true);
      if (const Key* k = light.find_key("sample_x")) a.sample_x = integer(*k, d, 1);
      if (const Key* k = light.find_key("sample_y")) a.sample_y = integer(*k, d, 1);
      if (const Key* k = light.find_key("fade_distance")) {
        a.fade_distance = number(*k, d, true);
        if (!(*a.fade_distance > 0)) bad_value(*k, "a positive distance");
      }
      if (const Key* k = light.find_key("fade_power")) a.fade_power = number(*k, d);
      if (const Key* k = light.find_key("rgb")) a.color = vector(*k, d, false);
      cam.area_lights.push_back(a);
    }
  }
  return cam;
}

VisType vistype(const Block& b, const Domain& d, std::vector<std::string>& warnings) {
  detail::check_vocabulary(b, kVisType, warnings);
  VisType v;
  v.where = b.where;
  v.id = integer(required(b, "id", "the number objects refer to with 'povvistype'"), d);
  // Identifiers or inline POV-Ray text, kept verbatim: waLBerla does not check them either (section 3.2).
  auto text = [&](const char* name, std::string& out) {
    if (const Key* k = b.find_key(name)) {
      if (k->value.empty()) bad_value(*k, std::string("a ") + name + " identifier or POV-Ray text");
      out = k->value.text;
    }
  };
  text("texture", v.texture);
  text("interior", v.interior);
  text("macro", v.macro);
  v.hollow = flag(b, "hollow");
  v.no_shadow = flag(b, "no_shadow");
  v.track = flag(b, "track");
  v.force = flag(b, "force");
  if (const Block* p = b.find_block("photons")) {
    detail::check_vocabulary(*p, kPhotons, warnings);
    v.photons =
        Photons{flag(*p, "collect"), flag(*p, "target"), flag(*p, "reflection"), flag(*p, "refraction")};
  }
  return v;
}

// Text a picture shows (a legend's title or unit): printable, one line, short enough to fit beside it.
std::string display_text(const Key& k) {
  const std::string t = word(k);
  if (t.size() > 40) bad_value(k, "at most 40 characters of text");
  for (unsigned char c : t)
    if (c < 0x20 || c == 0x7f) bad_value(k, "text without control characters");
  return t;
}

DensFieldSpec densfield(const Block& b, const Domain& d, int id, const Key*& vistype_key,
                        const Key*& legend_key, std::vector<std::string>& warnings) {
  detail::check_vocabulary(b, kDensField, warnings);
  DensFieldSpec s;
  s.id = id;
  s.where = b.where;
  detail::resolve_box(b, d, "DensField", s.box, s.whole_axis, warnings);

  const Key& f = required(b, "field", "the solver field to write, e.g. FIELD_VELOCITY");
  s.field = word(f);
  // The name becomes part of POV-Ray identifiers (FIELD_VELOCITY0), so it must be one.
  if (!is_identifier(s.field)) bad_value(f, "a field identifier such as FIELD_VELOCITY");

  if (const Key* k = b.find_key("range")) {
    const Range r = in_key(*k, [&] { return eval_range(k->value, d, false); });
    if (!(r.lo < r.hi)) bad_value(*k, "a range fmin..fmax with fmin < fmax");
    s.range_lo = r.lo;
    s.range_hi = r.hi;
  }
  if (const Key* k = b.find_key("precision")) {
    const int p = integer(*k, d);
    if (p != 1 && p != 2 && p != 4) bad_value(*k, "a precision of 1, 2 or 4 (bytes per voxel)");
    s.precision = p;
  }
  if (const Key* k = b.find_key("interpolation")) {
    const int i = integer(*k, d);
    if (i < 0 || i > 2) bad_value(*k, "an interpolation of 0 (none), 1 (trilinear) or 2 (tricubic)");
    s.interpolation = i;
  }
  const CellBox domain{{1, 1, 1}, d.cells};
  s.shipped = s.box.grown(s.halo()).intersect(domain);
  vistype_key = b.find_key("povvistype");
  if (vistype_key) s.povvistype = integer(*vistype_key, d);
  // `legend` is resolved against the look in load_povray, once every PovVisType is known.
  legend_key = b.find_key("legend");
  if (legend_key) s.legend = choice(*legend_key, {"on", "off"}) == "on";
  if (const Key* k = b.find_key("label")) s.label = display_text(*k);
  if (const Key* k = b.find_key("unit")) s.unit = display_text(*k);
  return s;
}

// `value 256;` or `value NOSLIP;`: a name is resolved at run time (resolve_flag); here it gets its built-in
// value, if it has one.
void flag_value(const Key& k, const Domain& d, CellFlagSpec& f) {
  if (!k.value.text.empty() && detail::is_name_start(k.value.text[0])) {
    if (!is_identifier(k.value.text))
      bad_value(k,
                "a flag name such as NOSLIP (a name the solver gives its flag) or the flag's integer value");
    f.name = k.value.text;
    f.value = builtin_flag_value(f.name);
    return;
  }
  const long long v = in_key(k, [&] { return eval_integer(k.value, d); });
  if (v < 1 || v > 4294967295LL) bad_value(k, "a flag value from 1 to 4294967295 (the flag's bits)");
  f.value = static_cast<std::uint32_t>(v);
}

CellFieldSpec cellfield(const Block& b, const Domain& d, int id, std::vector<const Key*>& vistype_keys,
                        std::vector<std::string>& warnings) {
  detail::check_vocabulary(b, kCellField, warnings);
  CellFieldSpec s;
  s.id = id;
  s.where = b.where;
  detail::resolve_box(b, d, "CellField", s.box, s.whole_axis, warnings);
  if (const Key* f = b.find_key("field")) {
    s.field = word(*f);
    if (!is_identifier(s.field)) bad_value(*f, "a flag field identifier such as FLAG_FIELD");
  }
  if (const Key* k = b.find_key("merge")) s.merge = choice(*k, {"on", "off"}) == "on";
  for (const Block& fb : b.blocks) {  // check_vocabulary let only `flag` blocks through
    detail::check_vocabulary(fb, kCellFlag, warnings);
    CellFlagSpec f;
    f.where = fb.where;
    flag_value(required(fb, "value", "the integer value of the flag to draw, e.g. 256"), d, f);
    // Two names may stand for the same bits, known only at run time (the adaptor refuses that then).
    for (const CellFlagSpec& other : s.flags)
      if (f.name.empty() ? other.name.empty() && other.value == f.value
                         : canonical_name(other.name) == canonical_name(f.name))
        throw ConfigError(fb.find_key("value")->value.where,
                          "flag value " + f.value_text() + " is given twice in this CellField (first at " +
                              other.where.str() + ")");
    const Key* vis = fb.find_key("povvistype");
    if (vis) f.povvistype = integer(*vis, d);
    f.wireframe = flag(fb, "wireframe");
    s.flags.push_back(f);
    vistype_keys.push_back(vis);
  }
  if (s.flags.empty())
    throw ConfigError(b.where,
                      "CellField without a 'flag' block (required: which flag values to draw, e.g. "
                      "'flag { value 256; povvistype 8; }')");
  return s;
}

FreeSurfaceSpec freesurface(const Block& b, const Domain& d, const Key*& vistype_key,
                            std::vector<std::string>& warnings) {
  detail::check_vocabulary(b, kFreeSurface, warnings);
  FreeSurfaceSpec s;
  s.where = b.where;
  if ((vistype_key = b.find_key("povvistype"))) s.povvistype = integer(*vistype_key, d, 0);
  if (const Key* k = b.find_key("smoothsurface")) {
    const double iso = number(*k, d);
    // Outside (0, 1) every fill level is on one side: there would never be a surface.
    if (!(iso > 0 && iso < 1)) bad_value(*k, "a fill level strictly between 0 and 1 (e.g. 0.5)");
    s.smoothsurface = iso;
  }
  if (const Key* k = b.find_key("digits")) {
    const int n = integer(*k, d);
    if (n < 1 || n > 9) bad_value(*k, "1 to 9 decimals for the mesh's coordinates (cells) and normals");
    s.digits = n;
  }
  if (const Key* k = b.find_key("simplify")) {
    const double dist = number(*k, d);
    if (!(dist >= 0) || !std::isfinite(dist)) bad_value(*k, "a distance in cells >= 0 (e.g. 0.1; 0: off)");
    // Glyph mode draws the surface's points: there is no mesh to simplify.
    if (s.glyphs() && dist > 0)
      throw ConfigError(k->value.where,
                        "in 'simplify': glyph mode has no mesh to simplify; add 'smoothsurface "
                        "ISO;' to draw the surface as a mesh");
    s.simplify = dist;
  }
  return s;
}

Resource resource(const Block& b, int& next_user_index, std::vector<std::string>& warnings) {
  detail::check_vocabulary(b, kResource, warnings);
  Resource r;
  r.where = b.where;
  const Key& f = required(b, "file", "the file to include");
  bool quoted = false;
  r.file = word(f, &quoted);
  if (r.file.empty()) bad_value(f, "a file name");
  // Report section 3: "name" is a POV-Ray standard include, a bare name a user file copied to res/.
  r.standard = quoted;
  r.index = quoted ? -1 : next_user_index++;
  r.append = flag(b, "append");
  return r;
}

void top_level_keys(const Block& pov, const Domain& d, PovrayConfig& c) {
  if (const Key* k = pov.find_key("spacing")) c.spacing = integer(*k, d, 1);
  if (const Key* k = pov.find_key("filename")) c.filename = word(*k);
  if (const Key* k = pov.find_key("server")) {
    // Written without "//" (waLBerla cuts lines there): `tcp:host:5555` is kept as tcp://host:5555.
    c.server = normalize_endpoint(word(*k)).endpoint;
    if (c.server.empty()) bad_value(*k, std::string("a ZeroMQ endpoint, ") + kEndpointForms);
  }
  if (const Key* k = pov.find_key("server_key")) {
    c.server_key = word(*k);
    c.server_key_where = k->value.where;
    if (const std::string why = z85_key_problem(c.server_key); !why.empty())
      bad_value(*k,
                "the server's CURVE public key (40 characters of Z85: the first word of the server's "
                "PREFIX.pub from povstream keygen); the value " +
                    why);
  }
  if (const Key* k = pov.find_key("client_key")) {
    c.client_key = word(*k);
    c.client_key_where = k->value.where;
    if (c.client_key.empty())
      bad_value(*k, "the path of this client's key file (PREFIX.key from povstream keygen)");
  }
  if (const Key* k = pov.find_key("queue"))
    c.queue_policy = choice(*k, {"drop", "block"}) == "drop" ? QueuePolicy::Drop : QueuePolicy::Block;
  if (const Key* k = pov.find_key("queue_mb")) {
    c.queue_mb = number(*k, d);
    if (!(c.queue_mb > 0)) bad_value(*k, "a positive number of megabytes");
  }
  if (const Key* k = pov.find_key("block_timeout")) {
    c.block_timeout_s = number(*k, d);
    if (!(c.block_timeout_s >= 0)) bad_value(*k, "a timeout of 0 or more seconds");
  }
  if (const Key* k = pov.find_key("close_timeout")) {
    c.close_timeout_s = number(*k, d);
    if (!(c.close_timeout_s >= 0)) bad_value(*k, "a timeout of 0 or more seconds");
  }
  if (const Key* k = pov.find_key("heartbeat")) {
    c.heartbeat_s = number(*k, d);
    if (!(c.heartbeat_s >= 0 && c.heartbeat_s <= 3600)) bad_value(*k, "0 (none) to 3600 seconds");
  }
  if (const Key* k = pov.find_key("server_timeout")) {
    c.server_timeout_s = number(*k, d);
    if (!(c.server_timeout_s > 0 && c.server_timeout_s <= 3600))
      bad_value(*k, "more than 0, at most 3600 seconds");
  }
  if (const Key* k = pov.find_key("layout"))
    c.layout = choice(*k, {"seamless", "patches"}) == "seamless" ? Layout::Seamless : Layout::Patches;
  if (const Key* k = pov.find_key("stamp")) c.stamp = choice(*k, {"on", "off"}) == "on";
  if (const Key* k = pov.find_key("dt")) {
    c.dt = number(*k, d);
    if (!(*c.dt > 0 && std::isfinite(*c.dt))) bad_value(*k, "the solver's time step in seconds, above 0");
  }
}

}  // namespace

PovrayConfig load_povray(const ParameterFile& file, const Domain& domain) {
  const std::vector<const Block*> povrays = file.root().find_blocks("povray");
  if (povrays.empty())
    throw ConfigError({file.path(), 1, 1}, "no 'povray' block: expected 'povray { ... }' at the top level");
  if (povrays.size() > 1)
    throw ConfigError(povrays[1]->where, "second 'povray' block (the first is at line " +
                                             std::to_string(povrays[0]->where.line) + "); use a single one");
  const Block& pov = *povrays[0];
  PovrayConfig c;
  c.domain = domain.cells;
  detail::check_vocabulary(pov, kPovray, c.warnings);
  top_level_keys(pov, domain, c);

  std::vector<const Key*> vistype_refs;       // per DensField, for the error if the id is undefined
  std::vector<const Key*> legend_refs;        // per DensField: its `legend` key, if any
  std::vector<const Key*> flag_vistype_refs;  // per CellField flag, in order
  std::vector<const Key*> vectorfield_vistype_refs;
  int user_resources = 0;
  for (const Block& b : pov.blocks) {  // in order of definition: that order numbers them
    const std::string kind = canonical_name(b.name);
    if (kind == "camera") {
      c.cameras.push_back(camera(b, domain, static_cast<int>(c.cameras.size()), c.warnings));
    } else if (kind == "resource") {
      c.resources.push_back(resource(b, user_resources, c.warnings));
    } else if (kind == "povvistype") {
      VisType v = vistype(b, domain, c.warnings);
      auto [it, fresh] = c.vistypes.emplace(v.id, v);
      if (!fresh)
        throw ConfigError(b.find_key("id")->value.where, "duplicate PovVisType id " + std::to_string(v.id) +
                                                             " (first defined at " + it->second.where.str() +
                                                             ")");
    } else if (kind == "densfield") {
      const Key* ref = nullptr;
      const Key* legend = nullptr;
      c.densfields.push_back(
          densfield(b, domain, static_cast<int>(c.densfields.size()), ref, legend, c.warnings));
      vistype_refs.push_back(ref);
      legend_refs.push_back(legend);
    } else if (kind == "cellfield") {
      c.cellfields.push_back(
          cellfield(b, domain, static_cast<int>(c.cellfields.size()), flag_vistype_refs, c.warnings));
    } else if (kind == "vectorfield") {
      const Key* ref = nullptr;
      c.vectorfields.push_back(
          detail::vectorfield(b, domain, static_cast<int>(c.vectorfields.size()), ref, c.warnings));
      vectorfield_vistype_refs.push_back(ref);
    }
  }
  // The free surface is the solver's top-level block (Listing 12), beside povray.
  const Key* freesurface_vistype_ref = nullptr;
  if (const std::vector<const Block*> fs = file.root().find_blocks("freesurface"); !fs.empty()) {
    if (fs.size() > 1)
      throw ConfigError(fs[1]->where, "second 'freesurface' block (the first is at line " +
                                          std::to_string(fs[0]->where.line) + "); use a single one");
    c.freesurface = freesurface(*fs[0], domain, freesurface_vistype_ref, c.warnings);
  }
  // Checked after the loop: a DensField or CellField may name a PovVisType defined further down (listing
  // 4 does).
  auto check_vistype = [&](const std::optional<int>& id, const Key* ref) {
    if (!id || c.vistypes.count(*id)) return;
    std::string defined;
    for (const auto& [n, v] : c.vistypes) defined += (defined.empty() ? "" : ", ") + std::to_string(n);
    throw ConfigError(
        ref->value.where,
        "povvistype " + std::to_string(*id) + " is not defined by any PovVisType block" +
            (defined.empty() ? std::string(" (none defined)") : " (defined ids: " + defined + ")"));
  };
  for (std::size_t i = 0; i < c.densfields.size(); ++i) {
    DensFieldSpec& df = c.densfields[i];
    check_vistype(df.povvistype, vistype_refs[i]);
    // A legend shows the look applied to a ramp: only a look that maps values to colours has one.
    const bool maps_colour = !df.povvistype || !c.vistypes.at(*df.povvistype).macro.empty();
    if (!legend_refs[i]) {
      df.legend = maps_colour;
    } else if (df.legend && !maps_colour) {
      throw ConfigError(legend_refs[i]->value.where,
                        "in 'legend': DensField " + std::to_string(df.id) + " has no colour map to show: " +
                            "its PovVisType " + std::to_string(*df.povvistype) +
                            " has no macro (a legend applies the look's macro to a ramp over 'range')");
    }
  }
  std::size_t flag_ref = 0;
  for (const CellFieldSpec& cf : c.cellfields)
    for (const CellFlagSpec& f : cf.flags) check_vistype(f.povvistype, flag_vistype_refs[flag_ref++]);
  if (c.freesurface) check_vistype(c.freesurface->povvistype, freesurface_vistype_ref);
  for (std::size_t i = 0; i < c.vectorfields.size(); ++i)
    check_vistype(c.vectorfields[i].povvistype, vectorfield_vistype_refs[i]);
  return c;
}

namespace {

// A vector key of whole positive counts (`domain <64,24,20>`, waLBerla's `blocks < 4, 2, 2 >`).
std::array<long long, 3> counts(const Key& k, const char* what) {
  const Domain none;  // the domain cannot be defined in terms of itself
  const Vec3 v = in_key(k, [&] { return eval_vector(k.value, none, false); });
  const double c[3] = {v.x, v.y, v.z};
  std::array<long long, 3> out{};
  for (int a = 0; a < 3; ++a) {
    if (!(c[a] >= 1 && c[a] < 2147483647.0) || c[a] != std::floor(c[a])) bad_value(k, what);
    out[a] = static_cast<long long>(c[a]);
  }
  return out;
}

// waLBerla's `DomainSetup` block (blockforest::createUniformBlockGridFromConfig): `cells`, or `blocks` times
// `cellsPerBlock`. nullptr if the block gives neither.
const Key* walberla_domain(const Block& b, std::array<int, 3>& cells) {
  if (const Key* k = b.find_key("cells")) {
    const auto c = counts(*k, "waLBerla's domain size in cells <X,Y,Z>, positive whole counts");
    for (int a = 0; a < 3; ++a) cells[a] = static_cast<int>(c[a]);
    return k;
  }
  const Key* nb = b.find_key("blocks");
  const Key* per = b.find_key("cellsPerBlock");
  if (!nb || !per) return nullptr;
  const auto n = counts(*nb, "waLBerla's number of blocks <X,Y,Z>, positive whole counts");
  const auto c = counts(*per, "waLBerla's cells per block <X,Y,Z>, positive whole counts");
  for (int a = 0; a < 3; ++a) {
    if (n[a] * c[a] >= 2147483647LL)
      bad_value(*per, "a domain (blocks times cellsPerBlock) below 2^31 cells");
    cells[a] = static_cast<int>(n[a] * c[a]);
  }
  return per;
}

}  // namespace

std::optional<Domain> find_domain(const ParameterFile& file) {
  for (const Block& b : file.root().blocks) {
    if (canonical_name(b.name) == "povray") continue;
    Domain d;
    const Domain none;
    if (const Key* k = b.find_key("domain")) {
      d.where = k->value.where;
      const auto c = counts(*k, "a domain size <X,Y,Z> of positive whole cell counts");
      for (int a = 0; a < 3; ++a) d.cells[a] = static_cast<int>(c[a]);
    } else if (canonical_name(b.name) != "domainsetup") {
      continue;
    } else if (const Key* k = walberla_domain(b, d.cells)) {
      d.where = k->value.where;
      d.key = canonical_name(k->name) == "cells" ? "cells" : "blocks` times `cellsPerBlock";
    } else {
      continue;
    }
    if (const Key* dx = b.find_key("dx")) {
      d.dx = number(*dx, none);
      d.dx_where = dx->value.where;
      if (!(d.dx > 0)) bad_value(*dx, "a positive cell size");
    }
    return d;
  }
  return std::nullopt;
}

}  // namespace povstream::config
