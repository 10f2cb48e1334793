// A rank that dies or stops sending, on the real Ingest fed the messages a ROUTER reads, on a fake clock
// (the tick argument; ticks 100 ms apart, as the server's loop makes them): frames close without a rank
// that is silent for rank_timeout and wait for it again when it sends; a frame still pending frame_timeout
// after its first message closes with what arrived; incomplete frames are delivered marked (or discarded
// by policy); a rank of the run saying Hello again and rank 0's Config again are accepted.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "ingest.hpp"
#include "povstream.pb.h"
#include "povstream/test/wire_messages.hpp"
#include "povstream/wire/cell_mask.hpp"

namespace wire = povstream::wire;
using namespace std::chrono;
using povstream::server::CompleteFrame;
using povstream::server::Ingest;
using povstream::server::IngestOptions;
using povstream::server::PayloadKind;

namespace {

constexpr std::uint64_t kRun = 0x11fe, kDigest = 0x99;

const char* kPrm = R"(
povray {
  CellField { x L 3..8; flag { value 256; } }
}
)";

class Harness {
 public:
  explicit Harness(IngestOptions o = options()) : router_(ctx_, zmq::socket_type::router) {
    router_.bind("inproc://ingest-liveness-" + std::to_string(reinterpret_cast<std::uintptr_t>(this)));
    ingest_ = std::make_unique<Ingest>(
        router_, o, [this](const std::string& why) { rejected.push_back(why); },
        [this](std::shared_ptr<const povstream::server::RunConfig>, CompleteFrame f) {
          delivered.push_back(std::move(f));
        });
  }
  static IngestOptions options() {
    IngestOptions o;
    o.frame_timeout = seconds(10);
    o.rank_timeout = seconds(2);
    return o;
  }
  wire::Header header(std::uint32_t rank) const { return povstream::test::header_of_run(kRun, rank); }
  void handle(const wire::Header& h, const std::string* bulk = nullptr, std::string id = "") {
    std::vector<zmq::message_t> parts;
    parts.emplace_back(id.empty() ? "rank" + std::to_string(h.rank()) : id);
    parts.emplace_back(h.SerializeAsString());
    if (bulk) parts.emplace_back(bulk->data(), bulk->size());
    ingest_->handle(parts);
  }
  void hello(std::uint32_t rank, std::uint32_t ranks, bool resent = false, const std::string& id = "") {
    auto h = header(rank);
    h.mutable_hello()->set_size(ranks);
    h.mutable_hello()->set_config_digest(kDigest);
    h.mutable_hello()->set_resent(resent);
    handle(h, nullptr, id);
  }
  void start(std::uint32_t ranks) {
    for (std::uint32_t r = 0; r < ranks; ++r) hello(r, ranks);
    config(kDigest);
  }
  void config(std::uint64_t digest) {
    auto h = header(0);
    auto* c = h.mutable_config();
    c->set_parameter_text(kPrm);
    c->set_parameter_path("cells.prm");
    for (int n : {10, 4, 3}) c->add_domain(n);
    c->set_dx(1);
    c->set_config_digest(digest);
    handle(h);
  }
  void end(std::uint32_t rank, std::uint64_t frame, std::uint32_t messages = 0) {
    auto h = header(rank);
    auto* e = h.mutable_end_of_frame();
    e->set_frame(frame);
    e->set_step(static_cast<std::int64_t>(10 * frame));
    e->set_messages(messages);
    e->set_config_digest(kDigest);
    handle(h);
  }
  void heartbeat(std::uint32_t rank) {
    auto h = header(rank);
    h.mutable_heartbeat();
    handle(h);
  }
  void bye(std::uint32_t rank) {
    auto h = header(rank);
    h.mutable_bye();
    handle(h);
  }
  // A CellField mask over x 3..8 (the whole CellField box), of a rank that owns it all.
  void mask(std::uint32_t rank, std::uint64_t frame, bool unchanged, const std::string& id = "") {
    std::vector<std::uint8_t> m(6 * 4 * 3);
    for (std::size_t i = 0; i < m.size(); ++i) m[i] = i % 3 == 0;
    std::vector<std::uint8_t> bytes;
    const wire::Encoding e = wire::encode_cell_mask(m.data(), m.size(), bytes);
    auto h = header(rank);
    auto* p = h.mutable_payload();
    p->set_frame(frame);
    p->set_kind(wire::PAYLOAD_KIND_CELLFIELD);
    p->set_encoding(e);
    p->set_type(wire::VALUE_TYPE_UINT8);
    p->set_components(1);
    auto* b = p->mutable_box();
    b->set_xlo(3), b->set_ylo(1), b->set_zlo(1), b->set_xhi(8), b->set_yhi(4), b->set_zhi(3);
    p->set_digest(wire::cell_mask_digest(e, bytes.data(), bytes.size()));
    p->set_unchanged(unchanged);
    const std::string bulk = unchanged ? std::string() : std::string(bytes.begin(), bytes.end());
    handle(h, &bulk, id);
  }
  // The server loop's ticks, 100 ms apart, for `d` of fake time.
  void run_for(steady_clock::duration d) {
    for (const auto end = now + d; now < end;) {
      now += milliseconds(100);
      ingest_->tick(now);
    }
  }
  Ingest& ingest() { return *ingest_; }

  std::vector<std::string> rejected;
  std::vector<CompleteFrame> delivered;
  steady_clock::time_point now = steady_clock::now();

 private:
  zmq::context_t ctx_{1};
  zmq::socket_t router_;
  std::unique_ptr<Ingest> ingest_;
};

}  // namespace

// Rank 2 of 3 dies after frame 1: frame 2 waits for it until it has been silent for rank_timeout, then is
// delivered with ranks 0 and 1, marked incomplete; frame 3 does not wait at all. When rank 2 sends again
// (a Heartbeat is enough) frames wait for it again.
TEST(IngestLiveness, ARankSilentForRankTimeoutIsNotWaitedForUntilItSendsAgain) {
  Harness h;
  h.start(3);
  h.run_for(milliseconds(200));
  for (std::uint64_t f = 0; f < 2; ++f)
    for (std::uint32_t r = 0; r < 3; ++r) h.end(r, f);
  ASSERT_EQ(h.delivered.size(), 2u);
  for (const auto& f : h.delivered) {
    EXPECT_TRUE(f.complete);
    EXPECT_EQ(f.ranks, 3);
    EXPECT_EQ(f.ranks_heard, 3);
  }
  h.end(0, 2), h.end(1, 2);  // rank 2 is gone
  // Ranks 0 and 1 stay alive (their Heartbeats); rank 2 is silent.
  for (int i = 0; i < 15 && h.delivered.size() == 2; ++i) {
    h.run_for(milliseconds(200));
    h.heartbeat(0), h.heartbeat(1);
  }
  ASSERT_EQ(h.delivered.size(), 3u) << "frame 2 still waits for the silent rank";
  EXPECT_EQ(h.ingest().ranks_gone(), 1u);
  const CompleteFrame& f2 = h.delivered[2];
  EXPECT_EQ(f2.frame, 2u);
  EXPECT_EQ(f2.step, 20);
  EXPECT_FALSE(f2.complete);
  EXPECT_EQ(f2.ranks, 3);
  EXPECT_EQ(f2.ranks_heard, 2);
  // The next frames: delivered as soon as the live ranks' parts are in, no tick needed.
  h.end(0, 3), h.end(1, 3);
  ASSERT_EQ(h.delivered.size(), 4u);
  EXPECT_FALSE(h.delivered[3].complete);
  EXPECT_EQ(h.ingest().frames_incomplete(), 2u);
  // Rank 2 comes back: its late part of frame 3 is ignored, frame 4 waits for it and is whole.
  h.heartbeat(2);
  EXPECT_EQ(h.ingest().ranks_gone(), 0u);
  h.end(2, 3);
  h.end(0, 4), h.end(1, 4);
  EXPECT_EQ(h.delivered.size(), 4u) << "frame 4 did not wait for the rank that sends again";
  h.end(2, 4);
  ASSERT_EQ(h.delivered.size(), 5u);
  EXPECT_TRUE(h.delivered[4].complete);
  EXPECT_EQ(h.delivered[4].ranks_heard, 3);
  EXPECT_TRUE(h.rejected.empty()) << h.rejected.front();
}

// A rank that is alive (it sends Heartbeats) but does not send its part: the frame closes frame_timeout
// after its first message. With write_incomplete off it is discarded, and counted.
TEST(IngestLiveness, AFrameStillPendingAfterFrameTimeoutIsClosedOrDiscardedByPolicy) {
  for (bool write : {true, false}) {
    IngestOptions o = Harness::options();
    o.frame_timeout = seconds(3);
    o.write_incomplete = write;
    Harness h(o);
    h.start(2);
    h.run_for(milliseconds(100));
    h.end(0, 0);
    h.run_for(milliseconds(1500));
    h.heartbeat(0), h.heartbeat(1);
    h.run_for(milliseconds(1300));
    h.heartbeat(0), h.heartbeat(1);
    EXPECT_TRUE(h.delivered.empty()) << "closed before its timeout";
    h.run_for(milliseconds(300));
    EXPECT_EQ(h.ingest().ranks_gone(), 0u);
    if (write) {
      ASSERT_EQ(h.delivered.size(), 1u);
      EXPECT_FALSE(h.delivered[0].complete);
      EXPECT_EQ(h.delivered[0].ranks_heard, 1);
      EXPECT_EQ(h.ingest().frames_discarded(), 0u);
    } else {
      EXPECT_TRUE(h.delivered.empty());
      EXPECT_EQ(h.ingest().frames_discarded(), 1u);
    }
    EXPECT_EQ(h.ingest().pending(), 0u);
  }
}

// Every rank silent at once is a paused solver, not a dead rank: frames are not closed for it (only by
// frame_timeout). A rank that said Bye is not waited for; the run is over once the others are gone.
TEST(IngestLiveness, AllRanksSilentHoldsFramesAndAByeIsNotWaitedFor) {
  IngestOptions o = Harness::options();
  o.frame_timeout = seconds(30);
  Harness h(o);
  h.start(3);
  h.end(0, 0), h.end(1, 0);
  h.run_for(seconds(10));
  EXPECT_TRUE(h.delivered.empty()) << "a paused solver's frame was closed";
  EXPECT_EQ(h.ingest().ranks_gone(), 0u);
  h.bye(1);  // rank 1 ends: ranks 0 and 2 are silent, and now gone
  EXPECT_FALSE(h.ingest().run_over());
  h.run_for(milliseconds(200));
  ASSERT_EQ(h.delivered.size(), 1u);
  EXPECT_EQ(h.delivered[0].ranks_heard, 2);
  EXPECT_EQ(h.ingest().ranks_gone(), 2u);
  EXPECT_TRUE(h.ingest().run_over()) << "every rank said Bye or is gone";
}

// A rank that never said hello is silent since the run began.
TEST(IngestLiveness, ARankThatNeverSaidHelloIsNotWaitedForAfterRankTimeout) {
  Harness h;
  h.hello(0, 2);
  h.config(kDigest);
  h.run_for(milliseconds(100));
  h.end(0, 0);
  for (int i = 0; i < 15 && h.delivered.empty(); ++i) {
    h.run_for(milliseconds(200));
    h.heartbeat(0);
  }
  ASSERT_EQ(h.delivered.size(), 1u);
  EXPECT_EQ(h.delivered[0].ranks_heard, 1);
  h.end(0, 1);
  EXPECT_EQ(h.delivered.size(), 2u);
  // It comes late: waited for from then on.
  h.hello(1, 2);
  h.end(0, 2);
  EXPECT_EQ(h.delivered.size(), 2u);
  h.end(1, 2);
  ASSERT_EQ(h.delivered.size(), 3u);
  EXPECT_TRUE(h.delivered[2].complete);
}

// Time ingest could not read (a gap of more than a second between ticks: the writers pushed back)
// counts against no rank and no frame.
TEST(IngestLiveness, AStallOfIngestItselfCountsAgainstNoRank) {
  Harness h;
  h.start(2);
  h.run_for(milliseconds(200));
  h.end(0, 0);
  h.now += seconds(20);  // one tick 20 s after the last one
  h.ingest().tick(h.now);
  h.run_for(milliseconds(500));
  EXPECT_TRUE(h.delivered.empty());
  EXPECT_EQ(h.ingest().ranks_gone(), 0u);
  h.end(1, 0);
  ASSERT_EQ(h.delivered.size(), 1u);
  EXPECT_TRUE(h.delivered[0].complete);
}

// After a reconnect a rank says Hello again from a new connection: accepted; rank 0 sends the run's
// Config again: accepted and ignored, another one rejected with the reason. An `unchanged` mask still
// stands for the last whole one, so frames keep their CellField.
TEST(IngestLiveness, HelloAndConfigAgainMidRunAreAcceptedAndMasksKeepWorking) {
  Harness h;
  h.start(1);
  h.mask(0, 0, false);
  h.end(0, 0, 1);
  ASSERT_EQ(h.delivered.size(), 1u);
  h.hello(0, 1, /*resent=*/true, "new-connection");
  h.config(kDigest);
  EXPECT_TRUE(h.rejected.empty()) << h.rejected.front();
  h.mask(0, 1, /*unchanged=*/true, "new-connection");
  h.end(0, 1, 1);
  ASSERT_EQ(h.delivered.size(), 2u);
  const auto& cf = h.delivered[1].of(PayloadKind::CellField);
  ASSERT_EQ(cf.size(), 1u);
  EXPECT_EQ(cf[0].bytes(), h.delivered[0].of(PayloadKind::CellField)[0].bytes());
  EXPECT_TRUE(h.delivered[1].complete);
  h.config(kDigest + 1);
  ASSERT_EQ(h.rejected.size(), 1u);
  EXPECT_NE(h.rejected[0].find("another configuration"), std::string::npos) << h.rejected[0];
  EXPECT_EQ(h.ingest().frames_discarded(), 0u);
}

// After every rank was quiet, one that speaks again does not make the others gone at once: they get their
// rank_timeout from then (a paused job resumes on all its ranks within moments).
TEST(IngestLiveness, AfterAllWereSilentTheOthersGetTheirRankTimeoutAgain) {
  IngestOptions o = Harness::options();
  o.frame_timeout = seconds(60);
  Harness h(o);
  h.start(3);
  h.end(0, 0);
  h.run_for(seconds(5));
  EXPECT_EQ(h.ingest().ranks_gone(), 0u);
  h.heartbeat(0);
  h.run_for(seconds(1));
  h.heartbeat(0);
  h.end(1, 0);  // rank 1 is back too
  h.run_for(seconds(1));
  EXPECT_EQ(h.ingest().ranks_gone(), 0u) << "marked gone the moment rank 0 spoke again";
  h.heartbeat(0), h.heartbeat(1);
  EXPECT_TRUE(h.delivered.empty());
  h.run_for(seconds(1));
  h.heartbeat(0), h.heartbeat(1);
  ASSERT_EQ(h.ingest().ranks_gone(), 1u) << "rank 2, silent while the others spoke";
  ASSERT_EQ(h.delivered.size(), 1u);
  EXPECT_EQ(h.delivered[0].ranks_heard, 2);
}
