// The server's side of wire v2 through a real ROUTER socket: Acks to each rank on its own connection,
// the configuration digests, and what the wire layer and the DensField stage refuse.
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <thread>

#include "povstream.pb.h"
#include "povstream/scene/df3.hpp"
#include "povstream/server/server.hpp"
#include "povstream/test/temp_dir.hpp"
#include "wire_client.hpp"

namespace fs = std::filesystem;
using namespace std::chrono;
using povstream::server::test::box;
using povstream::server::test::WireClient;
namespace wire = povstream::wire;

using povstream::test::TempDir;

namespace {

constexpr std::uint64_t kRun = 0xabcdef0123, kDigest = 0x1111;
constexpr milliseconds kPatience{20000};  // what a loaded machine may need; never reached when correct

// A server in a thread that stops once every rank said Bye (exit_after_run).
class Serving {
 public:
  explicit Serving(const fs::path& out) {
    povstream::server::ServeOptions o;
    o.listen = "tcp://127.0.0.1:*";
    o.out = out.string();
    o.exit_after_run = true;
    server_ = std::make_unique<povstream::server::Server>(o);
    endpoint_ = server_->bound_endpoint();
    thread_ = std::thread([this] { rc_ = server_->run(stop_); });
  }
  ~Serving() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  // Waits until the server ended by itself (every rank closed): its return code, or -1 if it did not.
  int finished() {
    const auto end = steady_clock::now() + kPatience;
    while (!done() && steady_clock::now() < end) std::this_thread::sleep_for(milliseconds(10));
    if (!done()) return -1;
    thread_.join();
    return rc_;
  }
  template <class Pred>
  bool wait_for(Pred pred) const {
    const auto end = steady_clock::now() + kPatience;
    while (!pred(server_->counters())) {
      if (steady_clock::now() > end) return false;
      std::this_thread::sleep_for(milliseconds(5));
    }
    return true;
  }
  const std::string& endpoint() const { return endpoint_; }
  povstream::server::ServeCounters counters() const { return server_->counters(); }

 private:
  bool done() const { return rc_.load() != -2; }
  std::unique_ptr<povstream::server::Server> server_;
  std::string endpoint_;
  std::atomic<bool> stop_{false};
  std::atomic<int> rc_{-2};
  std::thread thread_;
};

const char* kPrm = R"(
povray {
  DensField { x L 0..'domainX'; y L 0..'domainY'; z L 0..'domainZ'; field FIELD_DENS; range 0..10; precision 2; }
}
)";
const std::array<int, 3> kDomain{4, 2, 2};
const auto kAll = box({1, 1, 1}, {4, 2, 2});

std::vector<double> values(double v) {
  return std::vector<double>(std::size_t(kAll.cells()), v);
}

// Acks until (and with) the one that answers Bye; empty if it does not come.
std::vector<wire::Ack> acks_until_bye(WireClient& c) {
  std::vector<wire::Ack> out;
  const auto end = steady_clock::now() + kPatience;
  while (steady_clock::now() < end) {
    auto h = c.receive(milliseconds(100));
    if (!h) continue;
    EXPECT_TRUE(h->has_ack());
    out.push_back(h->ack());
    if (h->ack().bye()) return out;
  }
  ADD_FAILURE() << "no Ack answered the Bye";
  return out;
}

}  // namespace

TEST(Ingest, AcksAfterHelloAndByeOnTheRanksOwnConnection) {
  TempDir dir;
  Serving server(dir.path() / "out");
  WireClient r0(server.endpoint(), 0, kRun), r1(server.endpoint(), 1, kRun);
  r0.hello(2, kDigest);
  const auto a0 = r0.receive(kPatience);
  ASSERT_TRUE(a0 && a0->has_ack()) << "no Ack after Hello";
  EXPECT_EQ(a0->version(), wire::VERSION_CURRENT);
  EXPECT_EQ(a0->run_id(), kRun);
  EXPECT_EQ(a0->rank(), 0u);
  EXPECT_EQ(a0->ack().frames_received(), 0u);
  EXPECT_FALSE(a0->ack().bye());
  EXPECT_NE(a0->ack().server().find("povstream serve"), std::string::npos) << a0->ack().server();
  EXPECT_NE(a0->ack().server().find("(protocol " + std::to_string(wire::VERSION_CURRENT) + ")"), std::string::npos)
      << a0->ack().server();
  r1.hello(2, kDigest);
  const auto a1 = r1.receive(kPatience);
  ASSERT_TRUE(a1 && a1->has_ack());
  EXPECT_EQ(a1->rank(), 1u);  // rank 1's Ack on rank 1's connection
  EXPECT_FALSE(r0.receive(milliseconds(50))) << "rank 0 got rank 1's Ack";

  r0.config(kPrm, kDomain, kDigest);
  for (int f = 0; f < 3; ++f) {
    r0.densfield(f, 0, 0, box({1, 1, 1}, {2, 2, 2}), std::vector<double>(8, 1.0));
    r0.end_of_frame(f, 10 * f, 1, kDigest);
    r1.densfield(f, 0, 0, box({3, 1, 1}, {4, 2, 2}), std::vector<double>(8, 2.0));
    r1.end_of_frame(f, 10 * f, 1, kDigest);
  }
  r1.end_of_frame(3, 30, 0, kDigest, /*dropped=*/true);  // dropped by the rank: not delivered
  r0.bye(3, 3, 0);
  r1.bye(4, 3, 1);
  for (auto* c : {&r0, &r1}) {
    const auto acks = acks_until_bye(*c);
    ASSERT_FALSE(acks.empty());
    EXPECT_EQ(acks.back().frames_received(), 3u);
    EXPECT_EQ(acks.back().last_frame(), 2u);
    for (std::size_t i = 1; i < acks.size(); ++i)
      EXPECT_LE(acks[i - 1].frames_received(), acks[i].frames_received());
  }
  EXPECT_EQ(server.finished(), 0);
  EXPECT_EQ(server.counters().frames_written, 3u);
  EXPECT_EQ(server.counters().rejected, 0u);
}

// Between Hello and Bye an Ack comes while frames arrive, and never more than one per 250 ms.
TEST(Ingest, AcksWhileFramesArriveAtMostEvery250ms) {
  TempDir dir;
  Serving server(dir.path() / "out");
  WireClient r0(server.endpoint(), 0, kRun);
  const auto t0 = steady_clock::now();
  r0.hello(1, kDigest);
  ASSERT_TRUE(r0.receive(kPatience));  // the Hello's
  r0.config(kPrm, kDomain, kDigest);
  // Frames until an Ack reports some of them: no Bye needed for it.
  std::uint64_t sent = 0, acks = 0;
  std::optional<wire::Header> between;
  const auto end = steady_clock::now() + kPatience;
  while (!between && steady_clock::now() < end) {
    r0.densfield(sent, 0, 0, kAll, values(1.0));
    r0.end_of_frame(sent, std::int64_t(sent), 1, kDigest);
    ++sent;
    between = r0.receive(milliseconds(2));
  }
  ASSERT_TRUE(between && between->has_ack()) << "no Ack while frames arrived";
  EXPECT_FALSE(between->ack().bye());
  EXPECT_GT(between->ack().frames_received(), 0u);
  EXPECT_LE(between->ack().frames_received(), sent);
  ++acks;
  // Many frames quickly: still at most one Ack per 250 ms.
  for (int i = 0; i < 300; ++i, ++sent) {
    r0.densfield(sent, 0, 0, kAll, values(1.0));
    r0.end_of_frame(sent, std::int64_t(sent), 1, kDigest);
  }
  r0.bye(sent, sent, 0);
  const auto rest = acks_until_bye(r0);
  const auto elapsed = steady_clock::now() - t0;
  acks += rest.size();
  ASSERT_FALSE(rest.empty());
  EXPECT_EQ(rest.back().frames_received(), sent);
  EXPECT_EQ(rest.back().last_frame(), sent - 1);
  // Hello's and Bye's Acks aside, one per 250 ms at most (here: counted from before the Hello).
  const auto periodic_allowed = std::uint64_t(duration_cast<milliseconds>(elapsed).count() / 250 + 1);
  EXPECT_LE(acks - 1, periodic_allowed) << acks << " Acks for " << sent << " frames in "
                                        << duration_cast<milliseconds>(elapsed).count() << " ms";
  EXPECT_EQ(server.finished(), 0);
  EXPECT_EQ(server.counters().frames_written, sent);
}

// A rank whose Hello carries another configuration digest than rank 0's Config: its frames are refused
// (whether its Hello came before or after the Config), frames do not wait for it (they are written
// without it, marked incomplete), and the run still ends.
TEST(Ingest, RankOfAnotherConfigurationIsRefused) {
  for (bool hello_first : {true, false}) {
    TempDir dir;
    Serving server(dir.path() / "out");
    WireClient r0(server.endpoint(), 0, kRun), r1(server.endpoint(), 1, kRun);
    if (hello_first) {
      r1.hello(2, kDigest + 1);
      ASSERT_TRUE(r1.receive(kPatience));
    }
    r0.hello(2, kDigest);
    ASSERT_TRUE(r0.receive(kPatience));
    r0.config(kPrm, kDomain, kDigest);
    if (!hello_first) {
      ASSERT_TRUE(server.wait_for([](const auto& c) { return c.messages >= 2; }));
      r1.hello(2, kDigest + 1);
      ASSERT_TRUE(r1.receive(kPatience));
    }
    // Rank 1's data after the server knows the Config (the connections are read in any order).
    ASSERT_TRUE(server.wait_for([](const auto& c) { return c.messages >= 3; }));
    r0.densfield(0, 0, 0, box({1, 1, 1}, {2, 2, 2}), std::vector<double>(8, 1.0));
    r0.end_of_frame(0, 0, 1, kDigest);
    r1.densfield(0, 0, 0, box({3, 1, 1}, {4, 2, 2}), std::vector<double>(8, 1.0));
    r1.end_of_frame(0, 0, 1, kDigest + 1);
    r0.bye(1, 1, 0);
    r1.bye(1, 1, 0);
    const auto acks = acks_until_bye(r1);
    ASSERT_FALSE(acks.empty());
    EXPECT_EQ(acks.back().frames_received(), 0u) << "a refused rank's frames are not delivered";
    EXPECT_EQ(server.finished(), 0) << "hello first: " << hello_first;
    EXPECT_EQ(server.counters().frames_written, 1u) << "rank 0's part, without the refused rank's";
    EXPECT_GE(server.counters().rejected, 2u);  // rank 1's payload and end of frame
  }
}

// Every rank said hello with one digest and rank 0's Config, coming after their frames, carries another:
// both ranks are refused, and no frame with their data is written. (Refusing rank 1 stops frames waiting
// for it, which closed frame 1 with rank 0's data before rank 0 was refused: found by fuzz_ingest.)
TEST(Ingest, ConfigOfAnotherDigestThanEveryHelloWritesNoFrame) {
  TempDir dir;
  Serving server(dir.path() / "out");
  WireClient r0(server.endpoint(), 0, kRun), r1(server.endpoint(), 1, kRun);
  r0.hello(2, kDigest);
  r1.hello(2, kDigest);
  ASSERT_TRUE(r0.receive(kPatience));
  ASSERT_TRUE(r1.receive(kPatience));
  r0.densfield(1, 0, 0, box({1, 1, 1}, {2, 2, 2}), std::vector<double>(8, 1.0));
  r0.end_of_frame(1, 10, 1, kDigest);  // frame 1 waits for rank 1, which sends nothing of it
  ASSERT_TRUE(server.wait_for([](const auto& c) { return c.messages >= 4; }));
  r0.config(kPrm, kDomain, kDigest + 1);
  ASSERT_TRUE(server.wait_for([](const auto& c) { return c.messages >= 5; }));
  r0.bye(1, 1, 0);
  r1.bye(0, 0, 0);
  acks_until_bye(r0);
  acks_until_bye(r1);
  server.finished();
  EXPECT_EQ(server.counters().frames_written, 0u);
  EXPECT_FALSE(fs::exists(dir.path() / "out/dat/DensField0_1.df3"));
}

// An end of frame with another digest than the run's: that frame is discarded, the next one is written.
TEST(Ingest, EndOfFrameOfAnotherConfigurationDiscardsTheFrame) {
  TempDir dir;
  Serving server(dir.path() / "out");
  WireClient r0(server.endpoint(), 0, kRun);
  r0.hello(1, kDigest);
  r0.config(kPrm, kDomain, kDigest);
  r0.densfield(0, 0, 0, kAll, values(1.0));
  r0.end_of_frame(0, 0, 1, kDigest ^ 0xff);
  r0.densfield(1, 0, 0, kAll, values(1.0));
  r0.end_of_frame(1, 1, 1, kDigest);
  r0.bye(2, 2, 0);
  const auto acks = acks_until_bye(r0);
  ASSERT_FALSE(acks.empty());
  EXPECT_EQ(acks.back().frames_received(), 1u);
  EXPECT_EQ(acks.back().last_frame(), 1u);
  EXPECT_EQ(server.finished(), 0);
  EXPECT_EQ(server.counters().frames_written, 1u);
  EXPECT_EQ(server.counters().frames_discarded, 1u);
  EXPECT_FALSE(fs::exists(dir.path() / "out/dat/DensField0_0.df3"));
  EXPECT_TRUE(fs::exists(dir.path() / "out/dat/DensField0_1.df3"));
}

// Payload headers that do not describe their bulk part are rejected one by one (the frame they belong
// to is then incomplete); integer values pass the wire and are refused by the DensField stage.
TEST(Ingest, PayloadsAreValidatedAgainstTheirBulk) {
  TempDir dir;
  Serving server(dir.path() / "out");
  WireClient r0(server.endpoint(), 0, kRun);
  r0.hello(1, kDigest);
  r0.config(kPrm, kDomain, kDigest);
  const std::vector<double> v = values(5.0);
  auto payload = [&](std::uint64_t frame) {
    auto h = r0.header();
    auto* p = h.mutable_payload();
    p->set_frame(frame);
    p->set_kind(wire::PAYLOAD_KIND_DENSFIELD);
    p->set_encoding(wire::ENCODING_RAW);
    p->set_type(wire::VALUE_TYPE_FLOAT64);
    p->set_components(1);
    auto* b = p->mutable_box();
    b->set_xlo(1), b->set_ylo(1), b->set_zlo(1), b->set_xhi(4), b->set_yhi(2), b->set_zhi(2);
    return h;
  };
  std::uint64_t frame = 0;
  std::vector<wire::Header> bad;
  bad.push_back(payload(frame)), bad.back().mutable_payload()->set_kind(wire::PayloadKind(9));
  bad.push_back(payload(frame)), bad.back().mutable_payload()->set_kind(wire::PAYLOAD_KIND_UNSPECIFIED);
  bad.push_back(payload(frame)), bad.back().mutable_payload()->set_encoding(wire::ENCODING_UNSPECIFIED);
  bad.push_back(payload(frame)), bad.back().mutable_payload()->set_type(wire::ValueType(77));
  bad.push_back(payload(frame)), bad.back().mutable_payload()->set_components(0);
  bad.push_back(payload(frame)), bad.back().mutable_payload()->set_records(16);            // not a box
  bad.push_back(payload(frame)), bad.back().mutable_payload()->mutable_box()->set_xhi(5);  // 40 cells
  bad.push_back(payload(frame)), bad.back().mutable_payload()->mutable_box()->set_xhi(0);  // empty
  bad.push_back(payload(frame)), bad.back().mutable_payload()->set_type(wire::VALUE_TYPE_FLOAT32);  // 4 B
  bad.push_back(payload(frame)), bad.back().mutable_payload()->set_components(2);
  bad.push_back(payload(frame)), bad.back().mutable_payload()->mutable_box()->set_xlo(-2147483647);  // huge
  for (const auto& h : bad) r0.send(h, v.data(), v.size() * sizeof(double));
  r0.send(payload(frame));                // no bulk part
  r0.end_of_frame(frame, 0, 1, kDigest);  // announces one payload: none arrived, the frame is discarded
  const std::uint64_t rejected = bad.size() + 1;
  ASSERT_TRUE(server.wait_for([&](const auto& c) { return c.rejected >= rejected; }));

  // uint16 values of the right size: accepted by the wire, refused by the DensField stage (the frame is
  // written, its field is 0 where nothing valid arrived).
  ++frame;
  const std::vector<std::uint16_t> ints(std::size_t(kAll.cells()), 40000);
  auto h = payload(frame);
  h.mutable_payload()->set_type(wire::VALUE_TYPE_UINT16);
  r0.send(h, ints.data(), ints.size() * sizeof(std::uint16_t));
  r0.end_of_frame(frame, 1, 1, kDigest);
  // And a good frame.
  ++frame;
  r0.send(payload(frame), v.data(), v.size() * sizeof(double));
  r0.end_of_frame(frame, 2, 1, kDigest);
  r0.bye(3, 3, 0);
  EXPECT_EQ(server.finished(), 0);
  EXPECT_EQ(server.counters().rejected, rejected);
  EXPECT_EQ(server.counters().frames_written, 2u);
  EXPECT_EQ(server.counters().frames_discarded, 1u);
  const auto ints_frame = povstream::scene::read_df3((dir.path() / "out/dat/DensField0_1.df3").string());
  for (auto b : ints_frame.voxels) ASSERT_EQ(b, 0) << "integer values were written into a DensField";
  const auto good = povstream::scene::read_df3((dir.path() / "out/dat/DensField0_2.df3").string());
  EXPECT_EQ(good.at(0, 0, 0), 32768u);  // 5 of 0..10 in 2 bytes: round(0.5 * 65535)
}

// A refused rank's frames that arrived before the Config (when its digest could not be compared yet) are
// not delivered either: its Acks count none of them.
TEST(Ingest, FramesOfARankRefusedWhenTheConfigCameAreNotDelivered) {
  TempDir dir;
  Serving server(dir.path() / "out");
  WireClient r0(server.endpoint(), 0, kRun), r1(server.endpoint(), 1, kRun);
  r1.hello(2, kDigest + 1);
  r1.densfield(0, 0, 0, box({3, 1, 1}, {4, 2, 2}), std::vector<double>(8, 1.0));
  r1.end_of_frame(0, 0, 1, kDigest + 1);
  ASSERT_TRUE(server.wait_for([](const auto& c) { return c.messages >= 3; }));
  r0.hello(2, kDigest);
  r0.config(kPrm, kDomain, kDigest);
  r0.densfield(0, 0, 0, box({1, 1, 1}, {2, 2, 2}), std::vector<double>(8, 1.0));
  r0.end_of_frame(0, 0, 1, kDigest);
  r0.bye(1, 1, 0);
  r1.bye(1, 1, 0);
  const auto acks = acks_until_bye(r1);
  ASSERT_FALSE(acks.empty());
  EXPECT_EQ(acks.back().frames_received(), 0u);
  EXPECT_EQ(server.finished(), 0);
  EXPECT_EQ(server.counters().frames_written, 0u);
  EXPECT_EQ(server.counters().frames_discarded, 1u);  // frame 0 held rank 1's data
}

// A rank that reconnected says Hello again from a new connection: the server answers there (and no longer
// on the old one), rank 0's Config again (the same, with the run's digest) is accepted, and its frames go on
// being counted; another digest in a Config is rejected, and so is another Config with the run's digest.
TEST(Ingest, HelloAgainFromANewConnectionIsAnsweredThere) {
  TempDir dir;
  Serving server(dir.path() / "out");
  WireClient old(server.endpoint(), 0, kRun);
  old.hello(1, kDigest);
  ASSERT_TRUE(old.receive(kPatience));
  old.config(kPrm, kDomain, kDigest);
  old.densfield(0, 0, 0, kAll, values(1.0));
  old.end_of_frame(0, 0, 1, kDigest);
  ASSERT_TRUE(server.wait_for([](const auto& c) { return c.frames_written >= 1; }));
  WireClient again(server.endpoint(), 0, kRun);
  auto h = again.header();
  h.mutable_hello()->set_size(1);
  h.mutable_hello()->set_config_digest(kDigest);
  h.mutable_hello()->set_resent(true);
  h.mutable_hello()->set_next_frame(1);
  again.send(h);
  const auto a = again.receive(kPatience);
  ASSERT_TRUE(a && a->has_ack()) << "no Ack on the new connection";
  EXPECT_EQ(a->ack().frames_received(), 1u);
  again.config(kPrm, kDomain, kDigest);
  again.densfield(1, 0, 0, kAll, values(2.0));
  again.end_of_frame(1, 1, 1, kDigest);
  again.config(kPrm, kDomain, kDigest + 5);
  // Configs that claim the run's digest but are not its configuration: the digest is the sender's word.
  again.config(std::string(kPrm) + "\n// another file", kDomain, kDigest);
  again.config(kPrm, {kDomain[0] + 1, kDomain[1], kDomain[2]}, kDigest);
  again.bye(2, 2, 0);
  const auto acks = acks_until_bye(again);
  ASSERT_FALSE(acks.empty());
  EXPECT_EQ(acks.back().frames_received(), 2u);
  EXPECT_FALSE(old.receive(milliseconds(50))) << "an Ack went to the old connection";
  EXPECT_EQ(server.finished(), 0);
  EXPECT_EQ(server.counters().frames_written, 2u);
  EXPECT_EQ(server.counters().rejected, 3u)
      << "the Config of another digest, and the two that only claim the run's digest";
}
