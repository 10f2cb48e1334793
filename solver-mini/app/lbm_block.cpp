#include "lbm_block.hpp"

#include <mpi.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <thread>
#include <vector>

#include "povstream/config/expression.hpp"
#include "povstream/config/povray_config.hpp"

namespace lbm_mini {

namespace cfg = povstream::config;
using povstream::lbm::Collision;
using povstream::lbm::FaceCondition;

namespace {

[[noreturn]] void fail(const cfg::SourceLocation& where, const std::string& message) {
  throw cfg::ConfigError(where, message);
}

int as_int(double v, const cfg::Value& value, const char* what) {
  if (!(std::fabs(v - std::round(v)) < 1e-9) || std::fabs(v) > 2e9)
    fail(value.where, std::string(what) + " must be a whole number of cells, got " + value.text);
  return int(std::lround(v));
}

std::array<int, 3> int_vector(const cfg::Value& v, const cfg::Domain& d, const char* what) {
  const cfg::Vec3 x = cfg::eval_vector(v, d);
  return {as_int(x.x, v, what), as_int(x.y, v, what), as_int(x.z, v, what)};
}

std::array<double, 3> vec(const cfg::Value& v, const cfg::Domain& d) {
  const cfg::Vec3 x = cfg::eval_vector(v, d);
  return {x.x, x.y, x.z};
}

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

void read_face(const cfg::Key& key, const cfg::Domain& d, FaceCondition& face) {
  const cfg::Value& v = key.value;
  if (v.empty())
    fail(key.where, key.name + ": expected noslip, velocity <ux,uy,uz>, outflow [density] or periodic");
  std::size_t n = 0;
  while (n < v.text.size() && (std::isalnum(static_cast<unsigned char>(v.text[n])) || v.text[n] == '_')) ++n;
  const std::string kind = cfg::canonical_name(v.text.substr(0, n));
  std::size_t rest_at = n;
  while (rest_at < v.text.size() && std::isspace(static_cast<unsigned char>(v.text[rest_at]))) ++rest_at;
  cfg::Value rest;
  rest.text = v.text.substr(rest_at);
  rest.where = v.at(rest_at);
  if (kind == "noslip" || kind == "wall") {
    if (!rest.empty()) fail(rest.where, "noslip takes no value");
    face.kind = FaceCondition::Kind::NoSlip;
  } else if (kind == "velocity" || kind == "inflow") {
    if (rest.empty()) fail(v.at(n), "velocity needs the wall velocity, e.g. velocity <0,0.01,0>");
    face.kind = FaceCondition::Kind::Velocity;
    face.velocity = vec(rest, d);
  } else if (kind == "outflow" || kind == "pressure") {
    face.kind = FaceCondition::Kind::Outflow;
    face.density = rest.empty() ? 1.0 : cfg::eval_number(rest, d);
    if (!(face.density > 0)) fail(rest.where, "outflow density must be > 0");
  } else if (kind == "periodic") {
    if (!rest.empty()) fail(rest.where, "periodic takes no value");
    face.kind = FaceCondition::Kind::Periodic;
  } else {
    fail(v.where, "unknown boundary '" + v.text.substr(0, n) +
                      "': expected noslip, velocity <ux,uy,uz>, outflow [density] or periodic");
  }
}

// A 64-bit generator with a fixed definition (std::uniform_real_distribution is not the same on every
// standard library): the same seed gives the same medium everywhere.
struct SplitMix64 {
  std::uint64_t state;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double uniform() { return double(next() >> 11) * 0x1p-53; }  // [0, 1)
};

// Random overlapping spheres in `region` until `solid` of its cells are covered (each rank computes the
// same list from the parameter file).
std::vector<povstream::lbm::Sphere> porous_medium(const povstream::lbm::CellBox3& region, double solid,
                                                  double rmin, double rmax, std::uint64_t seed) {
  std::array<int, 3> n;
  for (int a = 0; a < 3; ++a) n[a] = region.hi[a] - region.lo[a] + 1;
  const std::size_t cells = std::size_t(n[0]) * n[1] * n[2];
  std::vector<unsigned char> covered(cells, 0);
  std::size_t count = 0;
  SplitMix64 rng{seed};
  std::vector<povstream::lbm::Sphere> out;
  while (double(count) < solid * double(cells) && out.size() < 10000000) {
    povstream::lbm::Sphere s;
    for (int a = 0; a < 3; ++a) s.center[a] = region.lo[a] - 1 + rng.uniform() * n[a];
    s.radius = rmin + rng.uniform() * (rmax - rmin);
    s.within = region;
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::max(region.lo[a], int(std::floor(s.center[a] - s.radius)));
      hi[a] = std::min(region.hi[a], int(std::ceil(s.center[a] + s.radius)) + 1);
    }
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y)
        for (int x = lo[0]; x <= hi[0]; ++x) {
          const double dx = x - 0.5 - s.center[0], dy = y - 0.5 - s.center[1], dz = z - 0.5 - s.center[2];
          if (dx * dx + dy * dy + dz * dz > s.radius * s.radius) continue;
          unsigned char& c = covered[(std::size_t(z - region.lo[2]) * n[1] + (y - region.lo[1])) * n[0] +
                                     (x - region.lo[0])];
          count += c == 0;
          c = 1;
        }
    out.push_back(s);
  }
  return out;
}

void read_porous(const cfg::Block& b, const cfg::Domain& d, povstream::lbm::Params& p) {
  double solid = 0.4, rmin = 4, rmax = 4;
  std::uint64_t seed = 1;
  povstream::lbm::CellBox3 region{{1, 1, 1}, p.domain};
  for (const cfg::Key& k : b.keys) {
    const std::string kn = cfg::canonical_name(k.name);
    if (k.value.empty()) fail(k.where, "key '" + k.name + "' needs a value");
    if (kn == "solid") {
      solid = cfg::eval_number(k.value, d);
      if (!(solid > 0 && solid < 1)) fail(k.value.where, "porous solid: a fraction between 0 and 1");
    } else if (kn == "radius") {
      if (k.value.text.find("..") != std::string::npos) {
        const cfg::Range r = cfg::eval_range(k.value, d, false);
        rmin = r.lo, rmax = r.hi;
      } else {
        rmin = rmax = cfg::eval_number(k.value, d);
      }
      if (!(rmin >= 0.5 && rmax >= rmin))
        fail(k.value.where, "porous radius: a..b with 0.5 <= a <= b (cells)");
    } else if (kn == "seed") {
      const long long s = cfg::eval_integer(k.value, d);
      if (s < 0) fail(k.value.where, "porous seed must be >= 0");
      seed = std::uint64_t(s);
    } else if (kn == "min") {
      region.lo = int_vector(k.value, d, "porous min");
    } else if (kn == "max") {
      region.hi = int_vector(k.value, d, "porous max");
    } else {
      fail(k.where, "unknown key '" + k.name + "' in porous (solid, radius, seed, min, max)");
    }
  }
  for (int a = 0; a < 3; ++a)
    if (region.lo[a] > region.hi[a] || region.lo[a] < 1 || region.hi[a] > p.domain[a])
      fail(b.where, std::string("porous: min..max must be non-empty and inside 1..") +
                        std::to_string(p.domain[a]) + " along " + "xyz"[a]);
  if (!b.blocks.empty()) fail(b.blocks.front().where, "unexpected block in porous");
  const auto spheres = porous_medium(region, solid, rmin, rmax, seed);
  p.spheres.insert(p.spheres.end(), spheres.begin(), spheres.end());
}

// `liquid { min <x,y,z>; max <x,y,z>; }`: a box of initially liquid cells (1-based, inclusive).
povstream::lbm::CellBox3 read_liquid(const cfg::Block& b, const cfg::Domain& d,
                                     const std::array<int, 3>& domain) {
  const cfg::Key* lo = b.find_key("min");
  const cfg::Key* hi = b.find_key("max");
  if (!lo || !hi) fail(b.where, "liquid needs `min <x,y,z>;` and `max <x,y,z>;` (cells, inclusive)");
  for (const cfg::Key& k : b.keys) {
    const std::string kn = cfg::canonical_name(k.name);
    if (kn != "min" && kn != "max") fail(k.where, "unknown key '" + k.name + "' in liquid (min, max)");
  }
  if (!b.blocks.empty()) fail(b.blocks.front().where, "unexpected block in liquid");
  povstream::lbm::CellBox3 box;
  box.lo = int_vector(lo->value, d, "liquid min");
  box.hi = int_vector(hi->value, d, "liquid max");
  for (int a = 0; a < 3; ++a)
    if (box.lo[a] > box.hi[a] || box.lo[a] < 1 || box.hi[a] > domain[a])
      fail(lo->value.where, std::string("liquid: min..max must be non-empty and inside 1..") +
                                std::to_string(domain[a]) + " along " + "xyz"[a]);
  return box;
}

}  // namespace

RunSettings read_lbm_block(const cfg::Block& block) {
  RunSettings run;
  auto& p = run.params;

  const cfg::Key* domain_key = block.find_key("domain");
  if (!domain_key) fail(block.where, "block '" + block.name + "' needs `domain <X,Y,Z>;` (cells)");
  p.domain = int_vector(domain_key->value, cfg::Domain{}, "domain");
  for (int a = 0; a < 3; ++a)
    if (p.domain[a] < 1) fail(domain_key->value.where, "domain: every axis needs at least one cell");
  cfg::Domain d;
  d.cells = p.domain;

  bool have_tau = false, have_nu = false, have_progress = false;
  const cfg::Key* tau_key = nullptr;
  povstream::lbm::FreeSurfaceParams fs;
  const cfg::Key *gravity_key = nullptr, *fs_key = nullptr, *force_key = nullptr;
  for (const cfg::Key& k : block.keys) {
    const std::string name = cfg::canonical_name(k.name);
    const cfg::Value& v = k.value;
    if (name != "domain" && v.empty()) fail(k.where, "key '" + k.name + "' needs a value");
    if (name == "domain") {
      // read above
    } else if (name == "timesteps") {
      run.timesteps = cfg::eval_integer(v, d);
      if (run.timesteps < 0) fail(v.where, "timesteps must be >= 0");
    } else if (name == "collision") {
      const std::string c = lower(cfg::eval_word(v));
      if (c == "trt")
        p.collision = Collision::TRT;
      else if (c == "bgk" || c == "srt")
        p.collision = Collision::BGK;
      else
        fail(v.where, "collision must be trt or bgk, got '" + v.text + "'");
    } else if (name == "tau") {
      p.tau = cfg::eval_number(v, d);
      have_tau = true;
      tau_key = &k;
    } else if (name == "viscosity" || name == "nu") {
      const double nu = cfg::eval_number(v, d);
      if (!(nu > 0)) fail(v.where, "viscosity must be > 0");
      p.tau = povstream::lbm::Params::tau_from_viscosity(nu);
      have_nu = true;
    } else if (name == "magic" || name == "lambda") {
      p.magic = cfg::eval_number(v, d);
      if (!(p.magic > 0)) fail(v.where, "magic (TRT Lambda) must be > 0");
    } else if (name == "force") {
      p.force = vec(v, d);
      force_key = &k;
    } else if (name == "periodic") {
      const auto per = int_vector(v, d, "periodic");
      for (int a = 0; a < 3; ++a) {
        if (per[a] != 0 && per[a] != 1) fail(v.where, "periodic: each entry is 0 or 1");
        p.periodic[a] = per[a] == 1;
      }
    } else if (name == "checkevery") {
      const long long n = cfg::eval_integer(v, d);
      if (n < 1) fail(v.where, "checkEvery must be >= 1");
      run.check_every = int(n);
    } else if (name == "progressevery") {
      const long long n = cfg::eval_integer(v, d);
      if (n < 1) fail(v.where, "progressEvery must be >= 1");
      run.progress_every = int(n);
      have_progress = true;
    } else if (name == "maxvelocity") {
      p.max_velocity = cfg::eval_number(v, d);
      if (!(p.max_velocity > 0)) fail(v.where, "maxVelocity must be > 0");
    } else if (name == "initialdensity") {
      p.initial_density = cfg::eval_number(v, d);
      if (!(p.initial_density > 0)) fail(v.where, "initialDensity must be > 0");
    } else if (name == "initialvelocity") {
      p.initial_velocity = vec(v, d);
    } else if (name == "dx") {
      // The physical cell size, for the povray block's plain (non-`L`) values (config::find_domain);
      // the solver itself works in lattice units.
      if (!(cfg::eval_number(v, d) > 0)) fail(v.where, "dx must be > 0");
    } else if (name == "gravity") {
      fs.gravity = vec(v, d);
      gravity_key = &k;
    } else if (name == "gasdensity") {
      fs.gas_density = cfg::eval_number(v, d);
      if (!(fs.gas_density > 0)) fail(v.where, "gasDensity must be > 0");
      fs_key = &k;
    } else if (name == "fillthreshold") {
      fs.threshold = cfg::eval_number(v, d);
      if (!(fs.threshold >= 0 && fs.threshold < 0.5)) fail(v.where, "fillThreshold must be in [0, 0.5)");
      fs_key = &k;
    } else {
      fail(k.where, "unknown key '" + k.name + "' in block '" + block.name + "'");
    }
  }
  if (have_tau && have_nu) fail(block.where, "give either tau or viscosity, not both");
  if (have_tau && !(p.tau > 0.5)) fail(tau_key->value.where, "tau must be > 0.5");
  if (!have_progress) run.progress_every = run.check_every;

  for (const cfg::Block& b : block.blocks) {
    const std::string name = cfg::canonical_name(b.name);
    if (name == "boundary") {
      for (const cfg::Key& k : b.keys) {
        static const char* faces[6] = {"xmin", "xmax", "ymin", "ymax", "zmin", "zmax"};
        const std::string face = cfg::canonical_name(k.name);
        int f = -1;
        for (int i = 0; i < 6; ++i)
          if (face == faces[i]) f = i;
        if (f < 0)
          fail(k.where, "unknown face '" + k.name + "': expected xmin, xmax, ymin, ymax, zmin or zmax");
        read_face(k, d, p.faces[f]);
        const bool periodic_axis = p.periodic[f / 2];
        const bool says_periodic = p.faces[f].kind == FaceCondition::Kind::Periodic;
        if (periodic_axis && !says_periodic)
          fail(k.where,
               "face " + k.name + " is on a periodic axis (periodic <...>): only `periodic` is allowed");
        if (!periodic_axis && says_periodic)
          fail(k.where, "face " + k.name + " is periodic but its axis is not: set it in `periodic <x,y,z>`");
      }
      if (!b.blocks.empty()) fail(b.blocks.front().where, "unexpected block in boundary");
    } else if (name == "obstacle") {
      const cfg::Key* lo = b.find_key("min");
      const cfg::Key* hi = b.find_key("max");
      if (!lo || !hi) fail(b.where, "obstacle needs `min <x,y,z>;` and `max <x,y,z>;` (cells, inclusive)");
      for (const cfg::Key& k : b.keys) {
        const std::string kn = cfg::canonical_name(k.name);
        if (kn != "min" && kn != "max" && kn != "flag")
          fail(k.where, "unknown key '" + k.name + "' in obstacle (min, max, flag)");
      }
      povstream::lbm::CellBox3 box;
      box.lo = int_vector(lo->value, d, "obstacle min");
      box.hi = int_vector(hi->value, d, "obstacle max");
      if (const cfg::Key* fk = b.find_key("flag")) {
        // One of lbm-mini's flag names (NOSLIP, MOVING_WALL, ...: povstream::lbm::kFlagNames) or a 16-bit
        // value: which cells a CellField's `flag { value ...; }` selects. Every obstacle is a resting
        // no-slip wall for the solver.
        long long v = -1;
        const std::string name = cfg::canonical_name(fk->value.text);
        for (const auto& f : povstream::lbm::kFlagNames)
          if (cfg::canonical_name(f.name) == name) v = f.bits;
        if (v < 0) v = cfg::eval_integer(fk->value, d);
        if (v < 1 || v > 65535 || v == povstream::lbm::FLUID)
          fail(fk->value.where, "obstacle flag: a flag name such as NOSLIP or a value from 2 to 65535");
        box.flag = std::uint16_t(v);
      }
      for (int a = 0; a < 3; ++a)
        if (box.lo[a] > box.hi[a] || box.lo[a] < 1 || box.hi[a] > p.domain[a])
          fail(lo->value.where, std::string("obstacle: min..max must be non-empty and inside 1..") +
                                    std::to_string(p.domain[a]) + " along " + "xyz"[a]);
      p.obstacles.push_back(box);
    } else if (name == "porous") {
      read_porous(b, d, p);
    } else if (name == "liquid") {
      fs.liquid.push_back(read_liquid(b, d, p.domain));
    } else {
      fail(b.where, "unknown block '" + b.name + "' in block '" + block.name + "'");
    }
  }
  try {
    p.validate();
  } catch (const std::invalid_argument& e) {
    fail(block.where, e.what());
  }
  if (!fs.liquid.empty()) {
    // The free-surface solver has no-slip walls and periodic axes only, gravity instead of a force.
    for (int f = 0; f < 6; ++f)
      if (!p.periodic[f / 2] && p.faces[f].kind != FaceCondition::Kind::NoSlip)
        fail(block.find_block("boundary")->where,
             std::string("a free-surface run (liquid { }) has no-slip walls only; face ") +
                 povstream::lbm::face_name(f) + " is not noslip");
    if (!p.obstacles.empty() || !p.spheres.empty())
      fail(block.where, "a free-surface run (liquid { }) takes no obstacle or porous blocks");
    if (force_key && (p.force[0] != 0 || p.force[1] != 0 || p.force[2] != 0))
      fail(force_key->where,
           "a free-surface run (liquid { }) takes `gravity` (an acceleration), not `force`");
    fs.domain = p.domain;
    fs.collision = p.collision;
    fs.tau = p.tau;
    fs.magic = p.magic;
    fs.periodic = p.periodic;
    fs.initial_density = p.initial_density;
    fs.max_velocity = p.max_velocity;
    try {
      fs.validate();
    } catch (const std::invalid_argument& e) {
      fail(gravity_key && std::string(e.what()).rfind("gravity", 0) == 0 ? gravity_key->value.where
                                                                         : block.where,
           e.what());
    }
    run.free_surface = fs;
  } else if (gravity_key || fs_key) {
    const cfg::Key* k = gravity_key ? gravity_key : fs_key;
    fail(k->where,
         "'" + k->name + "' belongs to a free-surface run: add a `liquid { min <..>; max <..>; }` block");
  }
  return run;
}

const char* lbm_block_help() {
  return R"(The solver block (waLBerla syntax, names case-insensitive, `//` comments):
  lbm {
    domain <50,50,50>;          // interior cells x, y, z (required)
    timesteps 3000;             // default 1000; --steps overrides
    collision trt;              // trt (default) or bgk
    tau 0.8;                    // relaxation time (TRT: tau+) > 0.5, or:
    viscosity 0.1;              //   nu = (tau - 1/2)/3 (give one of the two; default tau 0.8)
    magic 0.1875;               // TRT Lambda = (tau+ - 1/2)(tau- - 1/2), default 3/16
    force <0,0,0>;              // body force density (Guo forcing)
    periodic <0,0,0>;           // per axis, 0 or 1
    boundary {                  // non-periodic faces; a face not given is noslip
      xmin noslip;              //   half-way bounce-back wall
      ymin velocity <0,0.01,0>; //   bounce-back with momentum correction (velocity inflow)
      ymax outflow;             //   anti-bounce-back at fixed density (default 1: `outflow 1;`)
    }
    obstacle { min <20,20,15>; max <30,30,35>; }   // cells, 1-based, inclusive; repeatable;
                                // `flag MOVING_WALL;` (or a value) sets its cells' flag (default NOSLIP)
    porous { solid 0.4; radius 3..6; seed 7; min <1,9,1>; max <64,56,16>; }
                                // random overlapping spheres covering `solid` of the region's cells
    checkEvery 100;             // stop on NaN or |u| > maxVelocity, checked every N steps
    progressEvery 100;          // progress line every N steps (default checkEvery)
    maxVelocity 0.3;            // instability threshold of |u|
    initialDensity 1;           // initial equilibrium state (and reference density of inflows)
    initialVelocity <0,0,0>;
    dx 1;                       // physical cell size, only for the povray block's non-`L` values
    // A free-surface run (the breaking dam, cases/dam.prm): `liquid` boxes switch it on.
    liquid { min <1,1,1>; max <24,20,36>; }   // initial liquid cells, inclusive; repeatable
    gravity <0,0,-1e-4>;        // acceleration (lattice units, |g| <= 0.01 per component)
    gasDensity 1;               // rho_G: the gas pressure is rho_G / 3 (default 1)
    fillThreshold 1e-3;         // kappa: interface cells fill above (1 + kappa) rho, empty below -kappa rho
  }
A free-surface run has no-slip walls on the non-periodic faces, no obstacles, and streams the fill levels
(0 gas .. 1 liquid) of its blocks for the scene's `freesurface { }` block; FIELD_DENS and FIELD_VELOCITY too
if the scene asks for them (gas cells: rho_G, u = 0).
Obstacle cells carry the flag NOSLIP (256) in the flag field FLAG_FIELD, fluid cells FLUID (1): a
CellField { flag { value NOSLIP; } } draws them.
With a `povray { ... }` block in the same file the fields are streamed through the povstream adaptor
(endpoint: $POVSTREAM_ENDPOINT, else the block's `server` key); without one the solver runs alone.
)";
}

void pace_step(double t0, double step_time) {
  if (const double left = step_time - (MPI_Wtime() - t0); left > 0)
    std::this_thread::sleep_for(std::chrono::duration<double>(left));
}

}  // namespace lbm_mini
