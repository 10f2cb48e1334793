#include "patch.hpp"

#include <string>

#include "log.hpp"
#include "povstream/adaptor.hpp"

namespace povstream::adaptor {

config::CellBox validate_patch(std::string_view field, const povstream_patch& p,
                               const std::array<int, 3>& domain, int rank) {
  // Built only on failure: this runs for every patch of every frame.
  auto fail = [&](const std::string& why) {
    return AdaptorError(tag(rank) + " put_field('" + std::string(field) + "'): " + why);
  };
  if (!p.data) throw fail("data is NULL");
  if (p.type != POVSTREAM_FLOAT32 && p.type != POVSTREAM_FLOAT64) throw fail("unknown value type");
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

}  // namespace povstream::adaptor
