#include "povstream/test/wire_messages.hpp"

namespace povstream::test {

wire::Header header_of_run(std::uint64_t run_id, std::uint32_t rank) {
  wire::Header h;
  h.set_version(wire::VERSION_CURRENT);
  h.set_run_id(run_id);
  h.set_rank(rank);
  return h;
}

void set_box(wire::Payload& p, const std::array<int, 3>& lo, const std::array<int, 3>& hi) {
  auto* b = p.mutable_box();
  b->set_xlo(lo[0]), b->set_ylo(lo[1]), b->set_zlo(lo[2]);
  b->set_xhi(hi[0]), b->set_yhi(hi[1]), b->set_zhi(hi[2]);
}

ObjectRecord sphere_record(std::uint64_t id, double x, double y, double z) {
  namespace rec = wire::object_record;
  ObjectRecord r{};
  rec::put_id(r.data(), id);
  r[rec::kShape] = rec::kShapeSphere;
  r[rec::kVisType] = 1;
  r[rec::kSize] = 1;
  r[rec::kPosition] = x, r[rec::kPosition + 1] = y, r[rec::kPosition + 2] = z;
  r[rec::kRotation] = 1;
  r[rec::kForce] = 1;
  return r;
}

}  // namespace povstream::test
