#pragma once
// Building the wire messages the server expects (proto/povstream.proto).
#include <cstdint>
#include <string>

#include "povstream.pb.h"
#include "sender.hpp"

namespace povstream::adaptor {

// A Header with version, run and rank filled in; the caller sets the body.
wire::Header make_header(std::uint64_t run_id, int rank);
// Serializes straight into a zero-copy buffer of the sender's.
Bulk serialize(const wire::Header& header, Sender& sender);
// FNV-1a, 64 bit: the config digest (parameter text + resources) both sides can compute.
std::uint64_t fnv1a(const std::string& bytes, std::uint64_t seed = 1469598103934665603ull);

}  // namespace povstream::adaptor
