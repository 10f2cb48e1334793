// The DensField kind on the wire: a rank's patch of one DensField, raw values over a cell box inside the
// cells the DensField ships (its box and the layers its interpolation reads).
#include <cmath>

#include "../kind.hpp"

namespace povstream::server::kinds_builtin {
namespace {

std::string shape(std::uint32_t, Shape* out) {
  *out = Shape::Grid;
  return "";
}

std::string placement(const RunConfig& run, const Payload& p) {
  const auto& dfs = run.povray.densfields;
  if (p.item < 0 || static_cast<std::size_t>(p.item) >= dfs.size())
    return "a payload for DensField " + std::to_string(p.item) + ", the configuration has " +
           std::to_string(dfs.size());
  const config::DensFieldSpec& df = dfs[static_cast<std::size_t>(p.item)];
  if (!p.gridded || !df.shipped.contains(p.box))
    return "DensField " + std::to_string(p.item) + " payload box " + p.box.str() +
           " is not inside the cells the DensField ships, " + df.shipped.str();
  return "";
}

// Every DensField's range must quantize: finite, fmin < fmax, and neither so wide nor so narrow that
// the quantizer's scale overflows.
std::string check_run(const RunConfig& run) {
  for (const config::DensFieldSpec& df : run.povray.densfields) {
    const double width = df.range_hi - df.range_lo;
    if (!(std::isfinite(df.range_lo) && std::isfinite(df.range_hi) && std::isfinite(width) && width > 0 &&
          std::isfinite(2.0 * 4294967295.0 / width)))
      return "DensField " + std::to_string(df.id) + " (" + df.where.str() +
             "): its range cannot be quantized (finite, fmin < fmax, not too wide or narrow)";
  }
  return "";
}

}  // namespace

const Kind& densfield() {
  static const Kind k{PayloadKind::DensField, wire::PAYLOAD_KIND_DENSFIELD, "DensField", shape, false, placement,
                      check_run, nullptr,
                      [](const RunConfig& r) { return r.povray.densfields.size(); }};
  return k;
}

}  // namespace povstream::server::kinds_builtin
