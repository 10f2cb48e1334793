#pragma once
// Decoding and validation of what the ROUTER socket reads, before any of it is used: the Header of part 0
// (it must parse and speak this server's protocol version), a Payload's header against its bulk part,
// and a payload's place in the run's configuration. Each check returns "" or the reason, worded for the
// server's log. Pure functions of their arguments: the fuzz targets and the ingest thread call the same
// code.
#include <cstdint>
#include <string>
#include <vector>
#include <zmq.hpp>

#include "povstream.pb.h"
#include "povstream/server/frame.hpp"
#include "povstream/server/run.hpp"

namespace povstream::server {

// What the server accepts at most from the wire (docs/RELIABILITY.md, "Hostile and broken input"). Each
// bounds what one peer can make the server allocate; every figure is far above what a real run sends.
// One ZeroMQ message part (ZMQ_MAXMSGSIZE on the ROUTER): a larger one disconnects its peer. A rank's
// DensField patch of 2^27 float64 cells (512^3) still fits.
inline constexpr std::int64_t kMaxMessageBytes = std::int64_t(1) << 30;
inline constexpr std::uint32_t kMaxRanks = 1u << 20;  // ranks of one run
inline constexpr std::size_t kMaxHostBytes = 255;     // Hello.host (a host name has at most 253)
inline constexpr std::size_t kMaxPathBytes = 4096;    // Config.parameter_path, Resource.file
inline constexpr std::size_t kMaxParameterTextBytes = std::size_t(16) << 20;
inline constexpr std::size_t kMaxResources = 1024;                            // per Config
inline constexpr std::uint64_t kMaxResourceBytes = std::uint64_t(512) << 20;  // all of a Config's contents
// The domain: every cell count positive, at most kMaxDomainAxis along an axis (box arithmetic stays far
// from int's range) and kMaxDomainCells in all (the free surface's volume holds the whole domain).
inline constexpr int kMaxDomainAxis = 1 << 24;
inline constexpr std::int64_t kMaxDomainCells = std::int64_t(1) << 31;
inline constexpr double kMaxDx = 1e30;                        // Config.dx: finite, positive, not absurd
inline constexpr std::uint64_t kMaxObjectRecords = 1u << 20;  // records of one Objects payload
inline constexpr std::uint32_t kMaxIndex = 1u << 20;  // item, sub and patch numbers beyond this are absurd
// The last whole CellField mask of every piece (what `unchanged` stands for): pieces per rank, bytes per run.
inline constexpr std::size_t kMaxMasksPerRank = 4096;
inline constexpr std::uint64_t kMaxMaskBytes = std::uint64_t(1) << 30;

// A 64-bit id or digest as 16 hex digits, as the log writes them.
std::string hex(std::uint64_t v);

// Parses part 1 (part 0 is the routing id) into `h` and checks the protocol version.
std::string decode_header(const std::vector<zmq::message_t>& parts, wire::Header* h);

// Checks a Payload header against its bulk part; fills `out` (all but the bulk and the rank).
std::string check_payload(const wire::Payload& w, const zmq::message_t& bulk, Payload* out);

// A Hello: a rank of a run of 1..kMaxRanks ranks, a host name of printable characters.
std::string check_hello(const wire::Header& h);

// A Config message before its text is parsed: a 3-d domain within the caps, dx finite and positive, the
// parameter text, path and resources within their sizes, resource indices unique.
std::string check_config(const wire::Config& c);

// The run's configuration once parsed, for what its strings and numbers become in the scene: standard
// includes are relative names of plain characters (no "..", nothing absolute, no quote), the user
// resources' names hold no control characters (they appear in comments), vis types' inline POV-Ray text
// holds no directive ('#') outside strings, macros are identifiers, cameras and lights are finite; and
// each kind's own rules (kind.hpp: a DensField's range must quantize).
std::string check_run(const RunConfig& run);

// Where a payload lies in the run's configuration: its kind's rule (kind.hpp; e.g. a DensField's box
// inside the cells the DensField ships, a CellField's flag and box inside its CellField's).
std::string check_placement(const RunConfig& run, const Payload& p);

// Every payload of a frame (one that was complete before the configuration came): "" or the first reason,
// naming the rank.
std::string check_placements(const RunConfig& run, const CompleteFrame& f);

}  // namespace povstream::server
