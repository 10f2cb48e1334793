// The VectorField kind on the wire: a rank's samples of one VectorField, raw values of 3 components over
// a box of the VectorField's sample lattice (1-based sample indices, config::VectorFieldSpec::sample_box).
#include "../kind.hpp"

namespace povstream::server::kinds_builtin {
namespace {

std::string shape(std::uint32_t, Shape* out) {
  *out = Shape::Grid;
  return "";
}

std::string placement(const RunConfig& run, const Payload& p) {
  const auto& vfs = run.povray.vectorfields;
  if (p.item < 0 || static_cast<std::size_t>(p.item) >= vfs.size())
    return "a payload for VectorField " + std::to_string(p.item) + ", the configuration has " +
           std::to_string(vfs.size());
  const config::VectorFieldSpec& vf = vfs[static_cast<std::size_t>(p.item)];
  if (!p.gridded || !vf.sample_box().contains(p.box))
    return "VectorField " + std::to_string(p.item) + " payload box " + p.box.str() +
           " is not inside its sample lattice, " + vf.sample_box().str();
  return "";
}

}  // namespace

const Kind& vectorfield() {
  static const Kind k{PayloadKind::VectorField,
                      wire::PAYLOAD_KIND_VECTORFIELD,
                      "VectorField",
                      shape,
                      false,
                      placement,
                      nullptr,
                      nullptr,
                      [](const RunConfig& r) { return r.povray.vectorfields.size(); }};
  return k;
}

}  // namespace povstream::server::kinds_builtin
