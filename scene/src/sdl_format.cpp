// Number, vector and path formatting of the SDL writers.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "povstream/scene/scene_writer.hpp"
#include "sdl_util.hpp"

namespace povstream::scene {

std::string pov_number(double v) {
  if (!std::isfinite(v)) throw std::invalid_argument("POV-Ray has no notation for a non-finite number");
  if (v == 0) return "0";  // also -0
  // 15 significant digits, unless 13 already say it to within 1e-14: then 1.015 - 0.995 prints as 0.02,
  // not 0.0199999999999999 (both far below what a 4-byte df3 resolves, 2^-32 ~ 2.3e-10).
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.13g", v);
  if (std::fabs(std::strtod(buf, nullptr) - v) > 1e-14 * std::fabs(v))
    std::snprintf(buf, sizeof buf, "%.15g", v);
  return buf;
}

std::string pov_vector(const config::Vec3& v) {
  return "<" + pov_number(v.x) + ", " + pov_number(v.z) + ", " + pov_number(v.y) + ">";
}

std::string pov_color(const config::Vec3& rgb) {
  return "<" + pov_number(rgb.x) + ", " + pov_number(rgb.y) + ", " + pov_number(rgb.z) + ">";
}

std::string pov_string(const std::string& text) {
  std::string t = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') t += '\\';
    t += c;
  }
  return t + "\"";
}

std::string df3_path_patch(int densfield, int pid, int patch, std::uint64_t frame) {
  return "dat/" + std::to_string(pid) + "/DensField" + std::to_string(densfield) + "Patch" +
         std::to_string(patch) + "_" + std::to_string(frame) + ".df3";
}

std::string df3_path_seamless(int densfield, std::uint64_t frame) {
  return "dat/DensField" + std::to_string(densfield) + "_" + std::to_string(frame) + ".df3";
}

std::string densfield_frame_inc_path(int densfield, std::uint64_t frame) {
  return "dat/DensField" + std::to_string(densfield) + "_" + std::to_string(frame) + ".inc";
}

std::string densfield_inc_path_seamless(int densfield) {
  return "dat/DensField" + std::to_string(densfield) + ".inc";
}

std::string resource_path(int index) {
  return "res/resource" + std::to_string(index) + ".inc";
}

std::string camera_path(int id) {
  return "Cam" + std::to_string(id) + ".pov";
}

std::string globals_inc_path() {
  return "Globals.inc";
}

namespace detail {

std::string cells_text(const config::CellBox& b) {
  auto v = [](const std::array<int, 3>& a) {
    return "<" + std::to_string(a[0]) + "," + std::to_string(a[1]) + "," + std::to_string(a[2]) + ">";
  };
  return v(b.lo) + " to " + v(b.hi);
}

std::string pov_box_corners(const config::CellBox& b, const std::string& inset) {
  const config::Vec3 lo{double(b.lo[0] - 1), double(b.lo[1] - 1), double(b.lo[2] - 1)};
  const config::Vec3 hi{double(b.hi[0]), double(b.hi[1]), double(b.hi[2])};
  if (!inset.empty()) return pov_vector(lo) + " + " + inset + ", " + pov_vector(hi) + " - " + inset;
  return pov_vector(lo) + ", " + pov_vector(hi);
}

std::string unit_cube_call(const std::string& function, const config::CellBox& b) {
  const auto s = b.size();
  // POV-Ray x is waLBerla x, POV-Ray z is waLBerla y, POV-Ray y is waLBerla z.
  auto coord = [](const char* axis, int offset, int size) {
    const std::string shifted =
        offset == 0 ? std::string(axis) : "(" + std::string(axis) + "-" + std::to_string(offset) + ")";
    return size == 1 ? shifted : shifted + "/" + std::to_string(size);
  };
  return function + "(" + coord("x", b.lo[0] - 1, s[0]) + ", " + coord("z", b.lo[1] - 1, s[1]) + ", " +
         coord("y", b.lo[2] - 1, s[2]) + ")";
}

std::string frame_expr() {
  return "str(timestep,0,0)";
}

}  // namespace detail

}  // namespace povstream::scene
