#pragma once
// The report's povray blocks as typed configurations (what config::load_povray makes of them for a
// 50x50x50 domain), built directly so that the scene tests do not depend on the parser. Listings 4 and 7
// together are fixtures/canal.prm (listings_test.cpp checks the parser gives the same).
#include "povstream/config/povray_config.hpp"
#include "povstream/scene/scene_writer.hpp"

namespace povstream::scene::test {

inline config::CellBox cells(std::array<int, 3> lo, std::array<int, 3> hi) {
  config::CellBox b;
  b.lo = lo;
  b.hi = hi;
  return b;
}

// Listing 4: DensField 0 over the slice z = 25, FIELD_VELOCITY 0..0.017, 1 byte, PovVisType 5.
inline config::DensFieldSpec listing4_densfield() {
  config::DensFieldSpec df;
  df.id = 0;
  df.field = "FIELD_VELOCITY";
  df.box = cells({1, 1, 25}, {50, 50, 25});
  df.range_lo = 0.0;
  df.range_hi = 0.017;
  df.precision = 1;
  df.povvistype = 5;
  return df;
}

inline config::VisType listing4_vistype() {
  config::VisType vt;
  vt.id = 5;
  vt.texture = "pigment{ rgbt 0.9 }";
  vt.no_shadow = true;
  vt.hollow = true;
  vt.macro = "BlendedDensityInterior";
  return vt;
}

// Listing 7: DensField 1 in front of the obstacle, FIELD_DENS 0.98..1.02, 4 bytes, PovVisType 6.
inline config::DensFieldSpec listing7_densfield(int id = 1) {
  config::DensFieldSpec df;
  df.id = id;
  df.field = "FIELD_DENS";
  df.box = cells({10, 10, 1}, {40, 25, 50});
  df.range_lo = 0.98;
  df.range_hi = 1.02;
  df.precision = 4;
  df.povvistype = 6;
  return df;
}

inline config::VisType listing7_vistype() {
  config::VisType vt;
  vt.id = 6;
  vt.texture = "pigment{ rgbt 1.0 }";
  vt.no_shadow = true;
  vt.hollow = true;
  return vt;
}

inline config::Resource user_resource(const std::string& file, int index) {
  config::Resource r;
  r.file = file;
  r.standard = false;
  r.index = index;
  return r;
}

inline config::Resource standard_resource(const std::string& file) {
  config::Resource r;
  r.file = file;
  r.standard = true;
  r.index = -1;
  return r;
}

// Listing 4 with its vis type and resource (Densities.dat, resource 0).
inline config::PovrayConfig listing4_config(config::Layout layout) {
  config::PovrayConfig cfg;
  cfg.layout = layout;
  cfg.densfields.push_back(listing4_densfield());
  cfg.vistypes[5] = listing4_vistype();
  cfg.resources.push_back(user_resource("Densities.dat", 0));
  return cfg;
}

// The report's canal example: Listings 4 and 7 in one povray block.
inline config::PovrayConfig listings4and7_config(config::Layout layout) {
  config::PovrayConfig cfg = listing4_config(layout);
  cfg.densfields.push_back(listing7_densfield(1));
  cfg.vistypes[6] = listing7_vistype();
  return cfg;
}

// Every DensField on one process with one patch: its box.
inline PatchMap one_patch_each(const config::PovrayConfig& cfg) {
  PatchMap m;
  for (const auto& df : cfg.densfields) m[df.id][0] = {df.box};
  return m;
}

}  // namespace povstream::scene::test
