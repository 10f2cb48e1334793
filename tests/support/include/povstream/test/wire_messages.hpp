#pragma once
// Pieces of wire messages (proto/povstream.proto) that the tests build by hand, on either side of the
// connection: the fake server's Acks, the hand-made ranks' headers, a payload's cell box.
#include <array>
#include <cstdint>

#include "povstream.pb.h"

namespace povstream::test {

// A Header of the current version for `rank` of run `run_id`, with no body yet.
wire::Header header_of_run(std::uint64_t run_id, std::uint32_t rank);

// The payload's global cell box, lo..hi inclusive (1-based cells).
void set_box(wire::Payload& p, const std::array<int, 3>& lo, const std::array<int, 3>& hi);

}  // namespace povstream::test
