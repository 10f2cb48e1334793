#include "patch.hpp"

#include <string>

#include "log.hpp"
#include "povstream/adaptor.hpp"

namespace povstream::adaptor {

namespace {

config::CellBox validate(const char* call, std::string_view field, const povstream_patch& p,
                         const std::array<int, 3>& domain, int rank, bool flags) {
  // Built only on failure: this runs for every patch of every frame.
  auto fail = [&](const std::string& why) {
    return AdaptorError(tag(rank) + " " + call + "('" + std::string(field) + "'): " + why);
  };
  if (!p.data) throw fail("data is NULL");
  const bool floating = p.type == POVSTREAM_FLOAT32 || p.type == POVSTREAM_FLOAT64;
  const bool integer = p.type == POVSTREAM_UINT8 || p.type == POVSTREAM_UINT16 || p.type == POVSTREAM_UINT32;
  if (!floating && !integer) throw fail("unknown value type " + std::to_string(int(p.type)));
  if (flags && !integer)
    throw fail("a flag field has POVSTREAM_UINT8, UINT16 or UINT32 values, not floating point ones");
  if (!flags && !floating)
    throw fail("a field has POVSTREAM_FLOAT32 or FLOAT64 values (flag fields go to put_flags)");
  if (flags && p.components != 1)
    throw fail("a flag field has 1 component, got " + std::to_string(p.components));
  if (p.components != 1 && p.components != 3)
    throw fail("components must be 1 or 3, got " + std::to_string(p.components));
  if (p.ghost < 0) throw fail("negative ghost layers");
  config::CellBox b;
  for (int a = 0; a < 3; ++a) {
    b.lo[a] = p.lo[a];
    b.hi[a] = p.hi[a];
    if (p.lo[a] < 1 || p.hi[a] > domain[a] || p.lo[a] > p.hi[a])
      throw fail("block " + b.str() + " is not inside the domain <1,1,1> to <" + std::to_string(domain[0]) +
                 "," + std::to_string(domain[1]) + "," + std::to_string(domain[2]) + ">");
  }
  if (p.stride_x == 0 || p.stride_y == 0 || p.stride_z == 0 || (p.components == 3 && p.stride_c == 0))
    throw fail("a stride is 0");
  return b;
}

}  // namespace

config::CellBox validate_patch(std::string_view field, const povstream_patch& p,
                               const std::array<int, 3>& domain, int rank) {
  return validate("put_field", field, p, domain, rank, false);
}

config::CellBox validate_flag_patch(std::string_view field, const povstream_patch& p,
                                    const std::array<int, 3>& domain, int rank) {
  return validate("put_flags", field, p, domain, rank, true);
}

config::CellBox validate_fill_patch(const char* what, const povstream_patch& p, int components,
                                    const std::array<int, 3>& domain, int rank) {
  const config::CellBox b = validate("put_fill_levels", what, p, domain, rank, false);
  if (p.components != components)
    throw AdaptorError(tag(rank) + " put_fill_levels('" + what + "'): " +
                       (components == 1 ? "fill levels" : "normals") + " have " + std::to_string(components) +
                       " component" + (components == 1 ? "" : "s") + ", got " + std::to_string(p.components));
  return b;
}

}  // namespace povstream::adaptor
