#pragma once
// Pieces of wire messages (proto/povstream.proto) that the tests build by hand, on either side of the
// connection: the fake server's Acks, the hand-made ranks' headers, a payload's cell box, an object record.
#include <array>
#include <cstdint>

#include "povstream.pb.h"
#include "povstream/wire/object_record.hpp"

namespace povstream::test {

// A Header of the current version for `rank` of run `run_id`, with no body yet.
wire::Header header_of_run(std::uint64_t run_id, std::uint32_t rank);

// The payload's global cell box, lo..hi inclusive (1-based cells).
void set_box(wire::Payload& p, const std::array<int, 3>& lo, const std::array<int, 3>& hi);

// One Objects record (the layout of wire/object_record.hpp).
using ObjectRecord = std::array<double, wire::object_record::kDoubles>;

// A valid record to spoil: a sphere of radius 1 at (x, y, z), vis type 1, unrotated, pushed along x.
ObjectRecord sphere_record(std::uint64_t id, double x, double y, double z);

}  // namespace povstream::test
