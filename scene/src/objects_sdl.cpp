// The SDL of rigid objects: the frame's include dat/Objects_<frame>.inc and Globals.inc's objects section
// (report Sec. 4). The rotation convention and the drawing rules are in objects.hpp.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <string>

#include "povstream/scene/objects.hpp"
#include "povstream/scene/scene_writer.hpp"
#include "povstream/wire/object_record.hpp"
#include "sdl_util.hpp"

namespace povstream::scene {

namespace {

namespace rec = wire::object_record;  // the shapes' numbers and names
using config::Vec3;

constexpr double kPi = 3.14159265358979323846;

Vec3 sub(const Vec3& a, const Vec3& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
double norm(const Vec3& v) {
  return std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z);
}

std::string number(double v) {
  return pov_number_fast(v);
}

// "<x, y, z>" as written (no axis swap): vectors already in POV-Ray's axes.
std::string pov_xyz(double x, double y, double z) {
  return "<" + number(x) + ", " + number(y) + ", " + number(z) + ">";
}

// A solver point as POV-Ray's "<x, z, y>" (pov_vector's text).
std::string point(const Vec3& v) {
  return pov_xyz(v.x, v.z, v.y);
}

const config::VisType* vis_type_of(const config::PovrayConfig& cfg, int id) {
  if (id == 0) return nullptr;
  const auto it = cfg.vistypes.find(id);
  return it == cfg.vistypes.end() ? nullptr : &it->second;
}

// The object's modifiers: its vis type (Listing 2), or the default texture.
std::string object_modifiers(const config::PovrayConfig& cfg, const ObjectState& s) {
  const config::VisType* vt = vis_type_of(cfg, s.vis_type);
  if (!vt) {
    std::string t;
    if (s.vis_type != 0)
      t += "   // povvistype " + std::to_string(s.vis_type) + " is not defined: the default texture\n";
    return t + "   " + default_object_texture() + "\n";
  }
  std::string t = detail::vis_type_modifiers(*vt, "function { 0 }");
  if (vt->texture.empty()) t += "   " + default_object_texture() + "\n";
  return t;
}

// The texture of the object's track and force: its vis type's texture alone (its colour, without the
// interior, macro or photons of the object itself), or the default.
std::string accent_texture(const config::PovrayConfig& cfg, const ObjectState& s) {
  const config::VisType* vt = vis_type_of(cfg, s.vis_type);
  if (!vt || vt->texture.empty()) return "   " + default_object_texture() + "\n";
  config::VisType only;
  only.texture = vt->texture;
  return detail::vis_type_modifiers(only, "");
}

// The shape around the origin in POV-Ray's axes (the body's y and z swapped), without closing brace.
std::string shape_body(const ObjectState& s) {
  const Vec3& z = s.size;
  switch (s.shape) {
    case rec::kShapeSphere:
      return "sphere { <0, 0, 0>, " + number(z.x) + "\n";
    case rec::kShapeBox:
      return "box { " + pov_xyz(-z.x / 2, -z.z / 2, -z.y / 2) + ", " + pov_xyz(z.x / 2, z.z / 2, z.y / 2) +
             "\n";
    case rec::kShapeCapsule: {
      // Along the body's x axis (POV-Ray's x too). Without a cylindrical part a capsule is a sphere (a
      // cylinder of length 0 is an error in POV-Ray).
      if (!(z.y > 0)) return "sphere { <0, 0, 0>, " + number(z.x) + "\n";
      const std::string a = pov_xyz(-z.y / 2, 0, 0), b = pov_xyz(z.y / 2, 0, 0), r = number(z.x);
      return "merge {\n   cylinder { " + a + ", " + b + ", " + r + " }\n   sphere { " + a + ", " + r +
             " }\n   sphere { " + b + ", " + r + " }\n";
    }
    case rec::kShapeCylinder:
      return "cylinder { " + pov_xyz(-z.y / 2, 0, 0) + ", " + pov_xyz(z.y / 2, 0, 0) + ", " + number(z.x) +
             "\n";
    case rec::kShapePlane:
      // The body's +z axis is POV-Ray's +y axis in the body's swapped axes.
      return "plane { <0, 1, 0>, 0\n";
  }
  return "";
}

std::string track_sdl(const std::string& id, const FrameObject& o, const std::string& texture) {
  const double r = track_radius(o.state);
  std::string t = "// track of object " + id + ": " + std::to_string(o.track_points) +
                  " positions from frame " + std::to_string(o.track_from) + "\n";
  std::vector<const Vec3*> pts;
  pts.reserve(o.track_points);
  for (std::size_t i = 0; i < o.track_points; ++i)
    if (pts.empty() || norm(sub(o.track[i], *pts.back())) >= kTrackMinStep) pts.push_back(&o.track[i]);
  const std::string rs = number(r);
  if (pts.size() == 1) {
    t += "sphere { " + point(*pts[0]) + ", " + rs + "\n" + texture + "   no_shadow\n}\n";
    return t;
  }
  t += "union {\n";
  t += "   sphere { " + point(*pts[0]) + ", " + rs + " }\n";
  for (std::size_t i = 1; i < pts.size(); ++i) {
    const std::string b = point(*pts[i]);
    t += "   cylinder { " + point(*pts[i - 1]) + ", " + b + ", " + rs + " }\n";
    t += "   sphere { " + b + ", " + rs + " }\n";
  }
  t += texture + "   no_shadow\n}\n";
  return t;
}

std::string force_sdl(const std::string& id, const ObjectsFrame& f, const ObjectState& s,
                      const std::string& texture) {
  const double magnitude = norm(s.force);
  if (!(magnitude > 0) || !(f.max_force > 0) || magnitude < kForceMinFraction * f.max_force)
    return "// force of object " + id + ": " + number(magnitude) + ", not drawn\n";
  const double length = f.force_length * std::min(1.0, magnitude / f.max_force);
  const Vec3 d{s.force.x / magnitude, s.force.y / magnitude, s.force.z / magnitude};
  const Vec3 tip{s.position.x + length * d.x, s.position.y + length * d.y, s.position.z + length * d.z};
  std::string t = "// force of object " + id + ": |F| " + number(magnitude) + " of the run's largest " +
                  number(f.max_force) + "\n";
  t += "cone { " + point(s.position) + ", " + number(length / 10) + ", " + point(tip) + ", 0\n";
  t += texture + "}\n";
  return t;
}

}  // namespace

std::string pov_number_fast(double v) {
  if (!std::isfinite(v)) return pov_number(v);  // throws
  if (v == 0) return "0";
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 13);
  double back = 0;
  std::from_chars(buf, r.ptr, back);
  if (std::fabs(back - v) > 1e-14 * std::fabs(v))
    r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 15);
  return std::string(buf, r.ptr);
}

const char* shape_name(int shape) {
  const rec::ShapeRule* rule = rec::shape_rule(shape);
  return rule ? rule->name : "unknown shape";
}

Mat3 quaternion_matrix(const std::array<double, 4>& q) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  return Mat3{{{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
               {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
               {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}}};
}

Mat3 swap_yz_conjugate(const Mat3& m) {
  // (P m P)[i][j] = m[p(i)][p(j)] with p = (0, 2, 1).
  const int p[3] = {0, 2, 1};
  Mat3 r{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[i][j] = m[p[i]][p[j]];
  return r;
}

Mat3 multiply(const Mat3& a, const Mat3& b) {
  Mat3 r{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) r[i][j] += a[i][k] * b[k][j];
  return r;
}

Vec3 apply_matrix(const Mat3& m, const Vec3& v) {
  return {m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z, m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
          m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z};
}

Mat3 pov_rotate_matrix(const Vec3& deg) {
  const double a = deg.x * kPi / 180, b = deg.y * kPi / 180, c = deg.z * kPi / 180;
  const Mat3 rx{{{1, 0, 0}, {0, std::cos(a), -std::sin(a)}, {0, std::sin(a), std::cos(a)}}};
  const Mat3 ry{{{std::cos(b), 0, std::sin(b)}, {0, 1, 0}, {-std::sin(b), 0, std::cos(b)}}};
  const Mat3 rz{{{std::cos(c), -std::sin(c), 0}, {std::sin(c), std::cos(c), 0}, {0, 0, 1}}};
  return multiply(rz, multiply(ry, rx));
}

Vec3 pov_rotate_angles(const Mat3& m) {
  // m = Rz(c) Ry(b) Rx(a): m[2][0] = -sin b, m[2][1] = cos b sin a, m[2][2] = cos b cos a,
  // m[1][0] = sin c cos b, m[0][0] = cos c cos b.
  const double sb = std::max(-1.0, std::min(1.0, -m[2][0]));
  const double b = std::asin(sb);
  double a, c;
  if (std::fabs(sb) < 1 - 1e-12) {
    a = std::atan2(m[2][1], m[2][2]);
    c = std::atan2(m[1][0], m[0][0]);
  } else {
    // Gimbal lock (b = +-90 degrees): only a -+ c is defined; a = 0, then m[0][1] = -sin c, m[1][1] = cos c.
    a = 0;
    c = std::atan2(-m[0][1], m[1][1]);
  }
  const auto deg = [](double r) {
    const double d = r * 180 / kPi;
    return d == 0 ? 0.0 : d;  // no -0 in the scene text
  };
  return {deg(a), deg(b), deg(c)};
}

Vec3 object_rotation_angles(const std::array<double, 4>& q) {
  return pov_rotate_angles(swap_yz_conjugate(quaternion_matrix(q)));
}

double track_radius(const ObjectState& s) {
  double scale = 1;
  switch (s.shape) {
    case rec::kShapeSphere:
    case rec::kShapeCapsule:
    case rec::kShapeCylinder:
      scale = s.size.x;
      break;
    case rec::kShapeBox:
      scale = std::min({s.size.x, s.size.y, s.size.z}) / 2;
      break;
  }
  return 0.15 * (scale > 0 ? scale : 1);
}

std::string default_object_texture() {
  return "texture { pigment { rgb <1, 0.55, 0.1> } finish { phong 0.5 } }";
}

std::string objects_frame_inc_path(std::uint64_t frame) {
  return "dat/Objects_" + std::to_string(frame) + ".inc";
}

std::string objects_section(const config::PovrayConfig&) {
  const std::string file = "concat(\"dat/Objects_\", " + detail::frame_expr() + ", \".inc\")";
  std::string t;
  t += "/////////////////////////////////////////////////////////////////////\n";
  t += "// objects..\n";
  t += "/////////////////////////////////////////////////////////////////////\n";
  t += "// Rigid objects (docs/SCENE.md): dat/Objects_<frame>.inc declares object<id>_position (POV-Ray\n";
  t += "// <x,z,y>), object<id>_rotation (`rotate` angles in degrees: about x, then y, then z),\n";
  t += "// object<id>_present, object<id>_velocity and object<id>_force (POV-Ray <x,z,y>, the solver's units)\n";
  t += "// for every object known up to the frame, and draws the present ones with their\n";
  t += "// vis type, track and force. A run without objects has no such file.\n";
  t += "#if (file_exists(" + file + "))\n";
  t += "   #include " + file + "\n";
  t += "#end\n";
  return t;
}

std::string objects_frame_inc(const config::PovrayConfig& cfg, const ObjectsFrame& f) {
  std::string t;
  t += "// Objects, frame " + std::to_string(f.frame) + " (step " + std::to_string(f.step) +
       "): " + std::to_string(f.objects.size()) + " known\n";
  t += "// Tracks start at frame " + std::to_string(f.history_from) +
       (f.history_from > 0 ? ", the first frame this server received (it attached during the run)\n"
                           : ", the first of the run\n");
  t += "// Forces: a cone of length " + number(f.force_length) + " * |F| / " + number(f.max_force) +
       " (the run's largest |F| so far)\n";
  for (const auto& n : f.notes) t += "// " + n + "\n";
  t += "\n";
  // Declarations first, of every object known: a camera that follows an object still parses in a frame
  // where it is absent (it keeps its last known state). POV-Ray's symbol table has a fixed number of hash
  // buckets, so each identifier costs parse time in proportion to how many exist: a scene of 100 000
  // particles can leave them out (`Declare=object_declarations=0`); the objects are drawn with the same
  // numbers written out, so they do not need them.
  std::vector<std::string> rotations;
  rotations.reserve(f.objects.size());
  t += "#ifndef (object_declarations)\n   #declare object_declarations = 1;\n#end\n";
  t += "#if (object_declarations)\n";
  for (const auto& o : f.objects) {
    const std::string id = std::to_string(o.state.id);
    const Vec3 a = object_rotation_angles(o.state.rotation);
    rotations.push_back(pov_xyz(a.x, a.y, a.z));
    t += "#declare object" + id + "_position = " + point(o.state.position) + ";\n";
    t += "#declare object" + id + "_rotation = " + rotations.back() + ";\n";
    t += "#declare object" + id + "_present = " + (o.present ? "true" : "false") + ";\n";
    t += "#declare object" + id + "_velocity = " + point(o.state.velocity) + ";\n";
    t += "#declare object" + id + "_force = " + point(o.state.force) + ";\n";
  }
  t += "#end\n";
  for (std::size_t i = 0; i < f.objects.size(); ++i) {
    const FrameObject& o = f.objects[i];
    if (!o.present) continue;
    const ObjectState& s = o.state;
    const std::string id = std::to_string(s.id);
    const std::string body = shape_body(s);
    t += "\n// object " + id + ": " + shape_name(s.shape) + ", vis type " + std::to_string(s.vis_type) + "\n";
    if (body.empty()) {
      t += "// (not drawn: unknown shape " + std::to_string(s.shape) + ")\n";
      continue;
    }
    t += body + object_modifiers(cfg, s);
    t += "   rotate " + rotations[i] + " // object" + id + "_rotation\n";
    t += "   translate " + point(s.position) + " // object" + id + "_position\n";
    t += "}\n";
    const config::VisType* vt = vis_type_of(cfg, s.vis_type);
    if (vt && (vt->track || vt->force)) {
      const std::string accent = accent_texture(cfg, s);
      if (vt->track && o.track_points > 0) t += track_sdl(id, o, accent);
      if (vt->force) t += force_sdl(id, f, s, accent);
    }
  }
  return t;
}

}  // namespace povstream::scene
