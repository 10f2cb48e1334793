#include "inner_block.hpp"

#include <cctype>
#include <cmath>
#include <stdexcept>

namespace lbm_mini {

namespace cfg = povstream::config;
using Motion = povstream::lbm::MovingSphereParams::Motion;

namespace {

[[noreturn]] void fail(const cfg::SourceLocation& where, const std::string& message) {
  throw cfg::ConfigError(where, message);
}

std::array<double, 3> vec(const cfg::Value& v, const cfg::Domain& d, bool physical) {
  const cfg::Vec3 x = cfg::eval_vector(v, d, physical);
  return {x.x, x.y, x.z};
}

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

void read_material(const cfg::Block& b, const cfg::Domain& d, SphereSpec& s, bool& have_density) {
  for (const cfg::Key& k : b.keys) {
    const std::string kn = cfg::canonical_name(k.name);
    if (k.value.empty()) fail(k.where, "key '" + k.name + "' needs a value");
    if (kn == "material" || kn == "name") {
      s.material = cfg::eval_word(k.value);
    } else if (kn == "density") {
      s.physics.density = cfg::eval_number(k.value, d);
      if (!(s.physics.density > 0)) fail(k.value.where, "material density must be > 0");
      have_density = true;
    } else {
      fail(k.where, "unknown key '" + k.name + "' in material (material, density)");
    }
  }
  if (!b.blocks.empty()) fail(b.blocks.front().where, "unexpected block in material");
}

SphereSpec read_sphere(const cfg::Block& b, const cfg::Domain& d, const std::array<double, 3>& gravity) {
  SphereSpec s;
  s.where = b.where;
  s.physics.gravity = gravity;
  bool have_id = false, have_position = false, have_radius = false, have_density = false;
  const cfg::Key* motion_key = nullptr;
  for (const cfg::Key& k : b.keys) {
    const std::string kn = cfg::canonical_name(k.name);
    const cfg::Value& v = k.value;
    if (v.empty()) fail(k.where, "key '" + k.name + "' needs a value");
    if (kn == "id") {
      try {
        s.physics.id = cfg::eval_id(v, d);  // exact over 0 .. 2^64 - 1
      } catch (const cfg::ConfigError& e) {
        fail(v.where, "sphere id: " + e.message());
      }
      have_id = true;
    } else if (kn == "position") {
      s.physics.position = vec(v, d, true);
      have_position = true;
    } else if (kn == "radius") {
      s.physics.radius = cfg::eval_number(v, d, true);
      have_radius = true;
    } else if (kn == "povvistype") {
      const long long t = cfg::eval_integer(v, d);
      if (t < 0 || t > 2147483647) fail(v.where, "povvistype: a PovVisType id >= 0");
      s.vis_type = int(t);
    } else if (kn == "motion") {
      const std::string m = lower(cfg::eval_word(v));
      if (m == "free")
        s.physics.motion = Motion::Free;
      else if (m == "prescribed" || m == "fixed")
        s.physics.motion = Motion::Prescribed;
      else
        fail(v.where, "motion must be free or prescribed, got '" + v.text + "'");
      motion_key = &k;
    } else if (kn == "velocity" || kn == "linearvelocity") {
      s.physics.velocity = vec(v, d, false);
    } else if (kn == "angularvelocity") {
      s.physics.angular_velocity = vec(v, d, false);
    } else {
      fail(k.where, "unknown key '" + k.name +
                        "' in sphere (id, position, radius, povvistype, motion, velocity, angularVelocity)");
    }
  }
  for (const cfg::Block& m : b.blocks) {
    if (cfg::canonical_name(m.name) != "material")
      fail(m.where, "unknown block '" + m.name + "' in sphere (material)");
    read_material(m, d, s, have_density);
  }
  if (!have_id) fail(b.where, "sphere needs `id N;`");
  if (!have_position) fail(b.where, "sphere needs `position <x,y,z>;` (its centre)");
  if (!have_radius) fail(b.where, "sphere needs `radius r;`");
  if (s.physics.motion == Motion::Free && !have_density)
    fail(motion_key->where, "a free sphere needs its material's density: material { density D; }");
  return s;
}

}  // namespace

std::vector<SphereSpec> read_inner_blocks(const cfg::Block& root, const cfg::Domain& d,
                                          const povstream::lbm::Params& solver) {
  std::vector<SphereSpec> out;
  for (const cfg::Block* inner : root.find_blocks("inner")) {
    std::array<double, 3> gravity{0, 0, 0};
    for (const cfg::Key& k : inner->keys) {
      if (cfg::canonical_name(k.name) != "gravity")
        fail(k.where, "unknown key '" + k.name + "' in inner (gravity)");
      if (k.value.empty()) fail(k.where, "gravity needs a vector <gx,gy,gz>");
      gravity = vec(k.value, d, false);
    }
    for (const cfg::Block& b : inner->blocks) {
      const std::string name = cfg::canonical_name(b.name);
      if (name != "sphere")
        fail(b.where, "lbm-mini moves spheres only: unknown object '" + b.name + "' in inner (sphere)");
      out.push_back(read_sphere(b, d, gravity));
      SphereSpec& s = out.back();
      for (std::size_t i = 0; i + 1 < out.size(); ++i)
        if (out[i].physics.id == s.physics.id)
          fail(b.where, "sphere id " + std::to_string(s.physics.id) + " is taken by the sphere at " +
                            out[i].where.str());
      try {
        s.physics.validate(solver);
      } catch (const std::invalid_argument& e) {
        fail(b.where, e.what());
      }
      for (std::size_t i = 0; i + 1 < out.size(); ++i) {
        double d2 = 0;
        for (int a = 0; a < 3; ++a) {
          double x = s.physics.position[a] - out[i].physics.position[a];
          if (solver.periodic[a]) x -= solver.domain[a] * std::round(x / solver.domain[a]);
          d2 += x * x;
        }
        if (std::sqrt(d2) < s.physics.radius + out[i].physics.radius + 1)
          fail(b.where, "sphere " + std::to_string(s.physics.id) + " overlaps (or touches) sphere " +
                            std::to_string(out[i].physics.id) + " at " + out[i].where.str());
      }
    }
  }
  return out;
}

const char* inner_block_help() {
  return R"(Moving spheres (the report's Listing 3, with lbm-mini's motion keys; names case-insensitive):
  inner {
    gravity <0,0,-2e-5>;        // acceleration of free spheres, lattice units (default 0)
    sphere {                    // repeatable
      id 1;                     // the scene's object1_position / object1_rotation; unique, 0 .. 2^64 - 1
      position L <'domainX'/2.0, 'domainY'/2.0, 'domainZ'/2.0>;  // centre; cell i spans [i-1, i]
      radius   L 'domainZ'/8.0; // >= 1 cell; cells whose centre lies within it are solid
      material { material myMaterial; density 10; }   // solid density in units of the fluid's
      povvistype 1;             // its PovVisType (track; force; draw its path and its force)
      motion free;              // free: moved by the hydrodynamic force, gravity and buoyancy;
                                // prescribed (default): velocity and angularVelocity held fixed
      velocity <0.01,0,0>;      // initial (free) or constant (prescribed), cells per step
      angularVelocity <0,0,0>;  // radians per step about the solver's axes
    }
  }
A sphere must keep one cell from the walls; a free sphere stops one cell before a wall (no contact
model). Spheres must not overlap at the start (nothing keeps them apart later). Their cells carry the
flag VELOCITY (= MOVING_WALL, 512) in FLAG_FIELD. The rank whose block holds a sphere's centre puts its
state (povstream_put_objects) on every frame.
)";
}

}  // namespace lbm_mini
