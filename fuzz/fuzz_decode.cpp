// The server's message decoder (server/src/decode.hpp) on one multipart message (parts.hpp): the
// Header (decode_header), a Payload against its bulk part (check_payload), and a CellField payload's
// place in the run (check_placement, check_placements against run_fixture.hpp). Beyond "no crash, no
// undefined behaviour", what the decoder accepts must be safe to use as the stages use it: a raw
// payload's bulk is exactly its values, an accepted mask decodes.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "decode.hpp"
#include "parts.hpp"
#include "povstream/wire/cell_mask.hpp"
#include "run_fixture.hpp"

namespace server = povstream::server;
namespace wire = povstream::wire;

namespace {

[[noreturn]] void fail(const std::string& what) {
  std::fprintf(stderr, "fuzz_decode: %s\n", what.c_str());
  std::abort();
}

constexpr std::uint64_t kDecodeAtMost = 1u << 22;  // cells of an accepted mask decoded to confirm it

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  google::protobuf::SetLogHandler(nullptr);  // its complaints about invalid UTF-8 in strings cost time
  (void)povstream::fuzz::run_fixture();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<zmq::message_t> parts = povstream::fuzz::split_parts(data, size);
  wire::Header h;
  if (!server::decode_header(parts, &h).empty()) return 0;
  if (!h.has_payload()) return 0;
  const zmq::message_t empty;
  const zmq::message_t& bulk = parts.size() >= 3 ? parts[2] : empty;
  server::Payload p;
  if (!server::check_payload(h.payload(), bulk, &p).empty()) return 0;

  const bool mask =
      p.kind == server::PayloadKind::CellField || (p.kind == server::PayloadKind::Surface && p.gridded);
  const std::uint64_t n = p.gridded ? static_cast<std::uint64_t>(p.box.cells()) : p.records;
  if (p.gridded && p.box.empty()) fail("accepted an empty box " + p.box.str());
  if (!mask) {
    const unsigned __int128 expect =
        static_cast<unsigned __int128>(n) * unsigned(p.components) * server::value_size(p.type);
    if (expect != bulk.size()) fail("accepted a raw payload whose bulk is not its values");
  } else if (!h.payload().unchanged() && n <= kDecodeAtMost) {
    std::vector<std::uint8_t> cells(n);
    try {
      wire::decode_cell_mask(static_cast<wire::Encoding>(p.encoding), bulk.data<std::uint8_t>(), bulk.size(),
                             n, cells.data());
    } catch (const std::invalid_argument& e) {
      fail(std::string("accepted a mask that does not decode: ") + e.what());
    }
  }
  if (p.kind == server::PayloadKind::CellField) {
    const auto& run = povstream::fuzz::run_fixture();
    const std::string why = server::check_placement(run, p);
    if (why.empty()) {
      const auto& cf = run.povray.cellfields.at(static_cast<std::size_t>(p.item));
      if (!cf.box.contains(p.box)) fail("a CellField payload outside its CellField passed");
      if (static_cast<std::size_t>(p.sub) >= cf.flags.size())
        fail("a payload of a flag that does not exist passed");
    }
    server::CompleteFrame f;
    p.bulk = std::make_shared<zmq::message_t>(bulk.data(), bulk.size());
    f.payloads[server::PayloadKind::CellField].push_back(p);
    if (server::check_placements(run, f).empty() != why.empty())
      fail("check_placements and check_placement disagree");
  }
  return 0;
}
