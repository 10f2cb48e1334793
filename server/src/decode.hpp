#pragma once
// Decoding and validation of what the ROUTER socket reads, before any of it is used: the Header of part 0
// (it must parse and speak this server's protocol version), a Payload's header against its bulk part,
// and a payload's place in the run's configuration. Each check returns "" or the reason, worded for the
// server's log. Pure functions of their arguments: the fuzz targets and the ingest thread call the same
// code.
#include <string>
#include <vector>
#include <zmq.hpp>

#include "povstream.pb.h"
#include "povstream/server/frame.hpp"
#include "povstream/server/run.hpp"

namespace povstream::server {

// A 64-bit id or digest as 16 hex digits, as the log writes them.
std::string hex(std::uint64_t v);

// Parses part 1 (part 0 is the routing id) into `h` and checks the protocol version.
std::string decode_header(const std::vector<zmq::message_t>& parts, wire::Header* h);

// Checks a Payload header against its bulk part; fills `out` (all but the bulk and the rank).
std::string check_payload(const wire::Payload& w, const zmq::message_t& bulk, Payload* out);

// Where a CellField payload lies in the run's configuration: its CellField, flag and box.
std::string check_cellfield(const RunConfig& run, const Payload& p);

// Every CellField payload of a frame (one that was complete before the configuration came).
std::string check_cellfields(const RunConfig& run, const CompleteFrame& f);

}  // namespace povstream::server
