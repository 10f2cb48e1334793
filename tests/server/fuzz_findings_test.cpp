// What the fuzz targets (fuzz/) found in the server's decoding and ingest, each fixed and kept here so
// that it stays fixed. The inputs that found them are in fuzz/corpus/<target>/.
#include <gtest/gtest.h>

#include <climits>
#include <string>
#include <vector>

#include "decode.hpp"
#include "povstream.pb.h"
#include "povstream/wire/cell_mask.hpp"

namespace wire = povstream::wire;
using povstream::server::check_payload;
using povstream::server::Payload;

namespace {

// A mask payload (CellField flag 0, or a Surface's LIQUID part) over x xlo..xhi, y and z 1..1, every cell
// unselected: in run lengths (RUNS) a few bytes whatever the box.
std::string mask_payload(wire::PayloadKind kind, int xlo, int xhi, wire::Payload* w) {
  const std::uint64_t n = std::uint64_t(std::int64_t(xhi) - xlo + 1);
  std::string runs;
  for (std::uint64_t v = n;; v >>= 7) {  // LEB128: one run of n unselected cells
    if (v < 0x80) {
      runs += char(v);
      break;
    }
    runs += char((v & 0x7f) | 0x80);
  }
  w->set_frame(1);
  w->set_kind(kind);
  w->set_sub(0);
  w->set_encoding(wire::ENCODING_RUNS);
  w->set_type(wire::VALUE_TYPE_UINT8);
  w->set_components(1);
  auto* b = w->mutable_box();
  b->set_xlo(xlo), b->set_ylo(1), b->set_zlo(1), b->set_xhi(xhi), b->set_yhi(1), b->set_zhi(1);
  const auto* data = reinterpret_cast<const std::uint8_t*>(runs.data());
  w->set_digest(wire::cell_mask_digest(wire::ENCODING_RUNS, data, runs.size()));
  return runs;
}

std::string check(wire::PayloadKind kind, int xlo, int xhi) {
  wire::Payload w;
  const std::string bulk = mask_payload(kind, xlo, xhi, &w);
  Payload p;
  return check_payload(w, zmq::message_t(bulk.data(), bulk.size()), &p);
}

}  // namespace

// fuzz_decode (fuzz/corpus/fuzz_decode/surface-mask-box-wider-than-int, cellfield-mask-box-wider-than-int):
// a run-length mask is a few bytes for any number of cells, so a mask over a box 2^31 cells or more wide
// passed, and CellBox::size() (int per axis), which every stage uses, overflowed on it.
TEST(FuzzFindings, AMaskOverABoxWiderThanAnIntIsRefused) {
  for (auto kind : {wire::PAYLOAD_KIND_SURFACE, wire::PAYLOAD_KIND_CELLFIELD}) {
    const std::string wide = check(kind, 0, INT_MAX);
    EXPECT_NE(wide.find("absurd box"), std::string::npos) << wide;
    const std::string widest = check(kind, INT_MIN, INT_MAX);
    EXPECT_NE(widest.find("absurd box"), std::string::npos) << widest;
    EXPECT_EQ(check(kind, 1, 1 << 24), "");  // wide, but every axis fits in an int
    EXPECT_EQ(check(kind, INT_MIN, INT_MIN + 1000), "");
  }
}
