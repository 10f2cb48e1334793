// The CellField mask codec (proto/include/povstream/wire/cell_mask.hpp). Input: byte 0 the encoding
// (low two bits: UNSPECIFIED, RAW, BITMASK, RUNS), bytes 1-2 the cell count n (little-endian), the rest
// the encoded bytes. Checked:
//   - check_cell_mask accepts exactly what decode_cell_mask decodes (the server checks with the one and
//     the stages decode with the other), and decode throws nothing but std::invalid_argument;
//   - a decoded mask is 0/1 bytes and survives encode -> check -> decode unchanged;
//   - the rest of the input taken as a mask (any non-zero byte selected) round-trips, and the encoder
//     picks an encoding no longer than the bit mask, of the size bitmask_size / runs_size predict.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "povstream/wire/cell_mask.hpp"

namespace wire = povstream::wire;

namespace {

[[noreturn]] void fail(const char* what, const std::string& detail = "") {
  std::fprintf(stderr, "fuzz_cell_mask: %s %s\n", what, detail.c_str());
  std::abort();
}

// Encodes mask and checks everything the encoder promises, and that it decodes back to mask.
void round_trip(const std::uint8_t* mask, std::size_t n) {
  std::vector<std::uint8_t> out;
  const wire::Encoding e = wire::encode_cell_mask(mask, n, out);
  if (e != wire::ENCODING_BITMASK && e != wire::ENCODING_RUNS)
    fail("encoder chose encoding", std::to_string(e));
  const std::size_t predicted =
      e == wire::ENCODING_BITMASK ? wire::bitmask_size(n) : wire::runs_size(mask, n);
  if (out.size() != predicted) fail("encoded size differs from the predicted one");
  if (out.size() > wire::bitmask_size(n)) fail("encoding longer than the bit mask");
  if (const std::string why = wire::check_cell_mask(e, out.data(), out.size(), n); !why.empty())
    fail("the encoder's output is refused:", why);
  std::vector<std::uint8_t> back(n, 0xAA);
  wire::decode_cell_mask(e, out.data(), out.size(), n, back.data());
  for (std::size_t i = 0; i < n; ++i)
    if (back[i] != (mask[i] != 0)) fail("round trip changed cell", std::to_string(i));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 3) return 0;
  const auto e = static_cast<wire::Encoding>(data[0] & 3);
  const std::size_t n = std::size_t(data[1]) | std::size_t(data[2]) << 8;
  const std::uint8_t* bytes = data + 3;
  const std::size_t len = size - 3;

  const std::string why = wire::check_cell_mask(e, bytes, len, n);
  std::vector<std::uint8_t> mask(n, 0xAA);
  bool refused = false;
  try {
    wire::decode_cell_mask(e, bytes, len, n, mask.data());
  } catch (const std::invalid_argument&) {
    refused = true;
  }
  if (refused == why.empty()) fail("check and decode disagree; check says:", why.empty() ? "ok" : why);
  if (!refused) {
    for (std::size_t i = 0; i < n; ++i)
      if (mask[i] > 1) fail("decoded a cell that is neither 0 nor 1 at", std::to_string(i));
    round_trip(mask.data(), n);
    (void)wire::cell_mask_digest(e, bytes, len);
  }
  round_trip(bytes, len);
  return 0;
}
