// The Surface kind on the wire: a rank's block of the free surface in parts (Payload::sub is its
// wire::SurfacePart): the liquid, band and normal-band masks over the block, and the band's values and
// normals as records. The FreeSurface stage rebuilds the domain's fill levels from them.
#include "../kind.hpp"

namespace povstream::server::kinds_builtin {
namespace {

std::string shape(std::uint32_t part, Shape* out) {
  if (part > wire::SURFACE_PART_NORMALS)
    return "of unknown part " + std::to_string(part) + " (0 to 4: LIQUID to NORMALS)";
  const bool mask = part == wire::SURFACE_PART_LIQUID || part == wire::SURFACE_PART_BAND ||
                    part == wire::SURFACE_PART_NORMAL_BAND;
  *out = mask ? Shape::Mask : Shape::Records;
  return "";
}

config::CellBox domain_box(const RunConfig& run) {
  config::CellBox d;
  d.hi = run.domain.cells;
  return d;
}

std::string placement(const RunConfig& run, const Payload& p) {
  const config::CellBox domain = domain_box(run);
  if (p.gridded) {
    if (!domain.contains(p.box))
      return "a Surface payload box " + p.box.str() + " is not inside the domain " + domain.str();
    return "";
  }
  if (p.records > static_cast<std::uint64_t>(domain.cells()))
    return "a Surface payload of " + std::to_string(p.records) + " records, more than the domain's " +
           std::to_string(domain.cells()) + " cells";
  return "";
}

}  // namespace

const Kind& surface() {
  static const Kind k{PayloadKind::Surface, wire::PAYLOAD_KIND_SURFACE, "Surface", shape, false, placement,
                      nullptr, nullptr, nullptr};
  return k;
}

}  // namespace povstream::server::kinds_builtin
