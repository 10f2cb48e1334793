#pragma once
// The selection masks of CellField payloads on the wire: one 0/1 byte per cell in memory, and on the
// wire either a bit mask (ENCODING_BITMASK: n/8 bytes whatever the geometry) or run lengths
// (ENCODING_RUNS: a few bytes per run, far less for compact geometry such as a porous medium's solid or a
// few obstacles). The encoder picks the shorter one, so a mask never costs more than n/8 bytes (rounded
// up). Both the adaptor (encode) and the server (decode) link this; povstream.proto documents the formats.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "povstream.pb.h"

namespace povstream::wire {

// Encodes mask (0/1 bytes; any non-zero byte counts as selected, n cells) into the bytes that travel,
// replacing `out`; returns the encoding used (ENCODING_BITMASK or ENCODING_RUNS).
Encoding encode_cell_mask(const std::uint8_t* mask, std::size_t n, std::vector<std::uint8_t>& out);

// Decodes into n 0/1 bytes; throws std::invalid_argument naming the problem on malformed input (another
// encoding, a wrong size, set padding bits, truncated or overlong run lengths, runs that do not add up).
void decode_cell_mask(Encoding e, const std::uint8_t* data, std::size_t size, std::size_t n,
                      std::uint8_t* mask);

// What decode_cell_mask would refuse, without decoding: "" if the bytes are a valid mask of n cells.
// One pass over the bytes, no allocation (the server's ingest checks every payload with it).
std::string check_cell_mask(Encoding e, const std::uint8_t* data, std::size_t size, std::size_t n);

// Bytes of each encoding for this mask, without encoding it.
std::size_t bitmask_size(std::size_t n);
std::size_t runs_size(const std::uint8_t* mask, std::size_t n);

// FNV-1a (64 bit) over the encoding number and the encoded bytes: the Payload's `digest`. The encoding of a
// mask is deterministic, so equal masks of equal length have equal digests.
std::uint64_t cell_mask_digest(Encoding e, const std::uint8_t* data, std::size_t size);

}  // namespace povstream::wire
