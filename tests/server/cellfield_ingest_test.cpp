// Ingest of CellField payloads, on the real Ingest fed the messages a ROUTER reads: masks are checked
// against their encoding, digest and the run's CellFields, and `unchanged` payloads become the last
// whole mask of the same piece, so the frame a stage gets always holds whole masks.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "ingest.hpp"
#include "povstream.pb.h"
#include "povstream/test/wire_messages.hpp"
#include "povstream/wire/cell_mask.hpp"

namespace wire = povstream::wire;
using povstream::server::CompleteFrame;
using povstream::server::Ingest;
using povstream::server::PayloadKind;

namespace {

constexpr std::uint64_t kRun = 0x5eed, kDigest = 0x77;

const char* kPrm = R"(
povray {
  CellField { x L 3..8; flag { value 256; } flag { value 512; } }
}
)";

class Harness {
 public:
  Harness() : router_(ctx_, zmq::socket_type::router) {
    router_.bind("inproc://cellfield-ingest-" + std::to_string(reinterpret_cast<std::uintptr_t>(this)));
    ingest_ = std::make_unique<Ingest>(
        router_, 16, [this](const std::string& why) { rejected.push_back(why); },
        [this](std::shared_ptr<const povstream::server::RunConfig>, CompleteFrame f) {
          delivered.push_back(std::move(f));
        });
  }
  wire::Header header(std::uint32_t rank) const { return povstream::test::header_of_run(kRun, rank); }
  void handle(const wire::Header& h, const std::string* bulk = nullptr) {
    std::vector<zmq::message_t> parts;
    parts.emplace_back(std::string("id"));
    parts.emplace_back(h.SerializeAsString());
    if (bulk) parts.emplace_back(bulk->data(), bulk->size());
    ingest_->handle(parts);
  }
  void start(std::uint32_t ranks, bool with_config = true) {
    for (std::uint32_t r = 0; r < ranks; ++r) {
      auto h = header(r);
      h.mutable_hello()->set_size(ranks);
      h.mutable_hello()->set_config_digest(kDigest);
      handle(h);
    }
    if (with_config) config();
  }
  void config() {
    auto h = header(0);
    auto* c = h.mutable_config();
    c->set_parameter_text(kPrm);
    c->set_parameter_path("cells.prm");
    for (int n : {10, 4, 3}) c->add_domain(n);
    c->set_dx(1);
    c->set_config_digest(kDigest);
    handle(h);
  }
  // A CellField payload of `mask` over x xlo..xhi (y 1..4, z 1..3), encoded as the adaptor does.
  void mask(std::uint32_t rank, std::uint64_t frame, std::uint32_t flag, int xlo, int xhi,
            const std::vector<std::uint8_t>& m, bool unchanged = false, std::uint32_t item = 0) {
    std::vector<std::uint8_t> bytes;
    const wire::Encoding e = wire::encode_cell_mask(m.data(), m.size(), bytes);
    auto h = header(rank);
    auto* p = h.mutable_payload();
    p->set_frame(frame);
    p->set_kind(wire::PAYLOAD_KIND_CELLFIELD);
    p->set_item(item);
    p->set_sub(flag);
    p->set_patch(0);
    p->set_encoding(e);
    p->set_type(wire::VALUE_TYPE_UINT8);
    p->set_components(1);
    auto* b = p->mutable_box();
    b->set_xlo(xlo), b->set_ylo(1), b->set_zlo(1), b->set_xhi(xhi), b->set_yhi(4), b->set_zhi(3);
    p->set_digest(wire::cell_mask_digest(e, bytes.data(), bytes.size()));
    p->set_unchanged(unchanged);
    const std::string bulk = unchanged ? std::string() : std::string(bytes.begin(), bytes.end());
    handle(h, &bulk);
  }
  void end(std::uint32_t rank, std::uint64_t frame, std::uint32_t messages) {
    auto h = header(rank);
    auto* e = h.mutable_end_of_frame();
    e->set_frame(frame);
    e->set_step(static_cast<std::int64_t>(frame));
    e->set_messages(messages);
    e->set_config_digest(kDigest);
    handle(h);
  }
  std::uint64_t discarded() const { return ingest_->frames_discarded(); }

  std::vector<std::string> rejected;
  std::vector<CompleteFrame> delivered;

 private:
  zmq::context_t ctx_{1};
  zmq::socket_t router_;
  std::unique_ptr<Ingest> ingest_;
};

std::vector<std::uint8_t> pattern(std::size_t n, int seed) {
  std::vector<std::uint8_t> m(n);
  for (std::size_t i = 0; i < n; ++i) m[i] = (i * 7 + seed) % 5 < 2;
  return m;
}

std::vector<std::uint8_t> decoded(const povstream::server::Payload& p) {
  std::vector<std::uint8_t> m(static_cast<std::size_t>(p.box.cells()));
  wire::decode_cell_mask(static_cast<wire::Encoding>(p.encoding), static_cast<const std::uint8_t*>(p.data()),
                         p.bytes(), m.size(), m.data());
  return m;
}

TEST(CellFieldIngest, UnchangedPayloadsBecomeTheLastWholeMaskOfTheirPiece) {
  Harness h;
  h.start(2);
  const std::size_t n = 4 * 4 * 3;  // x 3..6 (rank 0) and 7..8 (rank 1, 2 * 4 * 3)
  const auto a0 = pattern(n, 0), b0 = pattern(n, 1), a1 = pattern(24, 2), b1 = pattern(24, 3),
             a0new = pattern(n, 4);
  for (std::uint64_t f = 0; f < 3; ++f) {
    h.mask(0, f, 0, 3, 6, f == 2 ? a0new : a0, f == 1);
    h.mask(0, f, 1, 3, 6, b0, f > 0);
    h.mask(1, f, 0, 7, 8, a1, f > 0);
    h.mask(1, f, 1, 7, 8, b1, f > 0);
    h.end(0, f, 2);
    h.end(1, f, 2);
  }
  EXPECT_TRUE(h.rejected.empty()) << h.rejected[0];
  ASSERT_EQ(h.delivered.size(), 3u);
  for (const auto& f : h.delivered) {
    const auto& cells = f.of(PayloadKind::CellField);
    ASSERT_EQ(cells.size(), 4u);
    for (const auto& p : cells) {
      ASSERT_GT(p.bytes(), 0u) << "frame " << f.frame << ": a stage gets a whole mask";
      const auto& want =
          p.rank == 0 ? (p.sub == 0 ? (f.frame == 2 ? a0new : a0) : b0) : (p.sub == 0 ? a1 : b1);
      EXPECT_EQ(decoded(p), want) << "frame " << f.frame << " rank " << p.rank << " flag " << p.sub;
      EXPECT_EQ(p.item, 0);
      EXPECT_EQ(p.box.lo[0], p.rank == 0 ? 3 : 7);
    }
  }
  EXPECT_EQ(h.discarded(), 0u);
}

TEST(CellFieldIngest, AnUnchangedMaskTheServerNeverSawDiscardsTheFrameUntilItComesWhole) {
  Harness h;
  h.start(1);
  const auto m = pattern(48, 0);
  h.mask(0, 0, 0, 3, 6, m, true);  // a server that attached late: the whole mask went to nobody
  h.mask(0, 0, 1, 3, 6, m, false);
  h.end(0, 0, 2);
  EXPECT_TRUE(h.delivered.empty());
  EXPECT_EQ(h.discarded(), 1u);
  // An unchanged payload whose digest is not the mask the server has: discarded too.
  h.mask(0, 1, 0, 3, 6, m, false);
  h.mask(0, 1, 1, 3, 6, pattern(48, 1), true);
  h.end(0, 1, 2);
  EXPECT_TRUE(h.delivered.empty());
  EXPECT_EQ(h.discarded(), 2u);
  // The next frame resolves: both pieces have whole masks of these digests now.
  h.mask(0, 2, 0, 3, 6, m, true);
  h.mask(0, 2, 1, 3, 6, m, true);
  h.end(0, 2, 2);
  ASSERT_EQ(h.delivered.size(), 1u);
  EXPECT_EQ(h.delivered[0].frame, 2u);
  EXPECT_TRUE(h.rejected.empty());
}

TEST(CellFieldIngest, MalformedMasksAreRefusedWithAReason) {
  Harness h;
  h.start(1);
  auto payload = [&](auto edit, std::string bulk) {
    auto hd = h.header(0);
    auto* p = hd.mutable_payload();
    p->set_kind(wire::PAYLOAD_KIND_CELLFIELD);
    p->set_encoding(wire::ENCODING_BITMASK);
    p->set_type(wire::VALUE_TYPE_UINT8);
    p->set_components(1);
    auto* b = p->mutable_box();
    b->set_xlo(3), b->set_ylo(1), b->set_zlo(1), b->set_xhi(6), b->set_yhi(4), b->set_zhi(3);  // 48 cells
    p->set_digest(wire::cell_mask_digest(wire::ENCODING_BITMASK,
                                         reinterpret_cast<const std::uint8_t*>(bulk.data()), bulk.size()));
    edit(*p);
    h.rejected.clear();
    h.handle(hd, &bulk);
    return h.rejected.empty() ? std::string("accepted") : h.rejected[0];
  };
  const std::string six(6, '\0');
  auto none = [](wire::Payload&) {};
  EXPECT_EQ(payload(none, six), "accepted");
  EXPECT_NE(payload(none, std::string(5, '\0')).find("a bit mask of 48 cells has 6 bytes, this one 5"),
            std::string::npos);
  EXPECT_NE(payload([](wire::Payload& p) { p.set_encoding(wire::ENCODING_RAW); }, six)
                .find("encoding 1 (BITMASK or RUNS)"),
            std::string::npos);
  EXPECT_NE(payload([](wire::Payload& p) { p.set_type(wire::VALUE_TYPE_UINT16); }, six).find("1 x uint16"),
            std::string::npos);
  EXPECT_NE(
      payload([](wire::Payload& p) { p.set_digest(p.digest() + 1); }, six).find("digest does not match"),
      std::string::npos);
  EXPECT_NE(payload([](wire::Payload& p) { p.set_unchanged(true); }, six)
                .find("an unchanged CellField payload with 6 bytes"),
            std::string::npos);
  EXPECT_NE(payload([](wire::Payload& p) { p.set_encoding(wire::ENCODING_RUNS); }, std::string("\x30\x05", 2))
                .find("the runs cover more than the mask's 48 cells"),
            std::string::npos);
  EXPECT_NE(payload([](wire::Payload& p) { p.mutable_box()->set_xhi(2); }, six).find("empty box"),
            std::string::npos);
}

TEST(CellFieldIngest, PiecesOutsideTheRunsCellFieldsDiscardTheirFrame) {
  Harness h;
  h.start(1);
  const auto m = pattern(48, 0);
  h.mask(0, 0, 2, 3, 6, m);  // flag 2 of a CellField with two
  h.end(0, 0, 1);
  EXPECT_EQ(h.discarded(), 1u);
  h.mask(0, 1, 0, 3, 6, m, false, 1);  // CellField 1 of a run with one
  h.end(0, 1, 1);
  EXPECT_EQ(h.discarded(), 2u);
  h.mask(0, 2, 0, 2, 5, m);  // x 2..5 reaches outside the CellField's x 3..8
  h.end(0, 2, 1);
  EXPECT_EQ(h.discarded(), 3u);
  h.mask(0, 3, 0, 3, 6, m);
  h.end(0, 3, 1);
  EXPECT_EQ(h.delivered.size(), 1u);
  EXPECT_TRUE(h.rejected.empty());
}

TEST(CellFieldIngest, FramesCompleteBeforeTheConfigurationAreCheckedWhenItComes) {
  Harness h;
  h.start(1, false);
  const auto m = pattern(48, 0);
  h.mask(0, 0, 5, 3, 6, m);  // no such flag: known only once the configuration is in
  h.end(0, 0, 1);
  h.mask(0, 1, 1, 3, 6, m);
  h.end(0, 1, 1);
  EXPECT_TRUE(h.delivered.empty());
  h.config();
  ASSERT_EQ(h.delivered.size(), 1u);
  EXPECT_EQ(h.delivered[0].frame, 1u);
  EXPECT_EQ(h.discarded(), 1u);
}

}  // namespace
