// The pieces Server is composed of, each on its own: the one Ack builder, the resend throttle, the
// router's memory of finished runs, the directories in use, and the tally of a server's counts.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <zmq.hpp>

#include "ack.hpp"
#include "povstream/test/temp_dir.hpp"
#include "resend_throttle.hpp"
#include "router.hpp"
#include "run_dir.hpp"
#include "run_session.hpp"
#include "serve_tally.hpp"

namespace fs = std::filesystem;
using namespace std::chrono;
namespace server = povstream::server;
namespace wire = povstream::wire;

namespace {

TEST(ServerParts, AckCarriesItsContentAndTheServersName) {
  server::AckContent a;
  a.frames_received = 7;
  a.last_frame = 12;
  a.bye = true;
  const wire::Header h = server::make_ack(0xabc, 3, 0x1234, a);
  EXPECT_EQ(h.version(), wire::VERSION_CURRENT);
  EXPECT_EQ(h.run_id(), 0xabcu);
  EXPECT_EQ(h.rank(), 3u);
  ASSERT_TRUE(h.has_ack());
  EXPECT_EQ(h.ack().frames_received(), 7u);
  EXPECT_EQ(h.ack().last_frame(), 12u);
  EXPECT_TRUE(h.ack().bye());
  EXPECT_FALSE(h.ack().resend());
  EXPECT_EQ(h.ack().instance(), 0x1234u);
  EXPECT_EQ(h.ack().server(), server::server_name());
  EXPECT_EQ(h.ack().server().rfind("povstream serve ", 0), 0u) << h.ack().server();
  EXPECT_NE(h.ack().server().find("(protocol " + std::to_string(wire::VERSION_CURRENT) + ")"),
            std::string::npos)
      << h.ack().server();
}

TEST(ServerParts, ResendAckCountsNothing) {
  server::AckContent a;
  a.resend = true;
  const wire::Header h = server::make_ack(1, 0, 9, a);
  EXPECT_TRUE(h.ack().resend());
  EXPECT_FALSE(h.ack().bye());
  EXPECT_EQ(h.ack().frames_received(), 0u);
  EXPECT_EQ(h.ack().instance(), 9u);
}

TEST(ServerParts, ResendThrottleAsksAConnectionOnceASecond) {
  server::ResendThrottle t;
  const auto t0 = steady_clock::now();
  EXPECT_TRUE(t.allow("a", t0));
  EXPECT_FALSE(t.allow("a", t0 + milliseconds(999)));
  EXPECT_TRUE(t.allow("b", t0 + milliseconds(999)));  // another connection is its own
  EXPECT_TRUE(t.allow("a", t0 + server::ResendThrottle::kEvery));
}

TEST(ServerParts, ResendThrottleIsBoundedAndForgetsOldConnections) {
  server::ResendThrottle t;
  const auto t0 = steady_clock::now();
  for (std::size_t i = 0; i < server::ResendThrottle::kConnectionsKept; ++i)
    ASSERT_TRUE(t.allow("c" + std::to_string(i), t0));
  EXPECT_FALSE(t.allow("one more", t0 + milliseconds(500)));  // all asked within the last second
  EXPECT_TRUE(t.allow("one more", t0 + seconds(1)));          // they are forgotten now
}

TEST(ServerParts, RouterFindsLiveRunsAndRemembersFinishedOnes) {
  zmq::context_t ctx;
  zmq::socket_t socket(ctx, zmq::socket_type::router);
  server::ServeOptions o;
  const auto session = [&](std::uint64_t id) {
    server::RunSessionEnv e;
    e.router = &socket;
    e.options = &o;
    e.reject = [](const std::string&) {};
    return std::make_unique<server::RunSession>(id, std::move(e));
  };
  server::Router r(2);
  EXPECT_FALSE(r.first_run());
  r.add(session(5));
  r.add(session(3));
  EXPECT_TRUE(r.full());
  EXPECT_EQ(r.first_run(), 5u);
  ASSERT_NE(r.find(3), nullptr);
  EXPECT_EQ(r.find(3)->run_id(), 3u);
  EXPECT_EQ(r.find(4), nullptr);

  auto idle = r.remove(3, false);  // went silent: it may come back
  ASSERT_TRUE(idle);
  EXPECT_EQ(r.find(3), nullptr);
  EXPECT_FALSE(r.finished(3));
  auto over = r.remove(5, true);  // every rank said Bye
  ASSERT_TRUE(over);
  EXPECT_TRUE(r.finished(5));
  EXPECT_EQ(r.size(), 0u);
  EXPECT_EQ(r.first_run(), 5u);  // the first run stays the first

  for (std::uint64_t id = 100; id < 100 + server::Router::kFinishedKept; ++id) r.remove(id, true);
  EXPECT_FALSE(r.finished(5));  // the oldest are forgotten
  EXPECT_TRUE(r.finished(100 + server::Router::kFinishedKept - 1));
}

TEST(ServerParts, RunDirsInUseGiveEveryRunItsOwn) {
  const povstream::test::TempDir tmp;
  const fs::path& root = tmp.path();
  server::RunDirsInUse dirs(root.string());
  const server::RunDir a = dirs.claim(1, "");
  const server::RunDir b = dirs.claim(2, "");
  EXPECT_EQ(fs::path(a.path), root.lexically_normal());
  EXPECT_NE(a.path, b.path);                  // the root is in use by run 1
  EXPECT_EQ(dirs.claim(1, "").path, a.path);  // a run's own directory is not "in use" for itself
  dirs.release(a.path);
  EXPECT_EQ(dirs.claim(3, "").path, a.path);  // free again (and empty: no manifest yet)
}

TEST(ServerParts, TallyKeepsTheCountsOfRemovedRuns) {
  server::ServeTally t;
  t.message(100);
  t.message(20);
  t.reject("test");
  t.run_started();
  t.run_resumed();
  EXPECT_EQ(t.resend_requested(), 1u);
  EXPECT_EQ(t.resend_requested(), 2u);
  server::RunSessionCounters s;
  s.frames_written = 4;
  s.frames_discarded = 1;
  s.renders_ok = 3;
  t.add(s);
  t.add(s);
  const server::ServeCounters c = t.counters();
  EXPECT_EQ(c.messages, 2u);
  EXPECT_EQ(c.bytes, 120u);
  EXPECT_EQ(c.rejected, 1u);
  EXPECT_EQ(c.runs, 1u);
  EXPECT_EQ(c.runs_resumed, 1u);
  EXPECT_EQ(c.resend_requests, 2u);
  EXPECT_EQ(c.frames_written, 8u);
  EXPECT_EQ(c.frames_discarded, 2u);
  EXPECT_EQ(c.renders_ok, 6u);
}

}  // namespace
