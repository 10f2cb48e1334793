// The stream survives the server (issue 12): asked for the run again, a second server on the same
// endpoint, a server replacing the old one while the rank closes, a server gone after server_timeout, and
// a quiet rank's heartbeats.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "adaptor_support.hpp"

using namespace povstream::adaptor::test;
using namespace std::chrono;

// A server that does not know the run (it was restarted, or replaced another) answers with Ack.resend:
// the rank says Hello again before its next frame's payloads, rank 0 sends its Config, the masks go whole.
TEST(AdaptorResync, AnAckAskingForTheRunAgainBringsHelloConfigAndWholeMasks) {
  FakeServer server(FakeServer::Answer::ResendOnce, /*ack_every_frame=*/true);
  TempDir dir;
  auto a = open_resync(dir, server.endpoint());
  auto fl = channel_flags<std::uint16_t>();
  put_frame(*a, 0, fl);
  // The Ack with resend comes after frame 0's EndOfFrame: frames go on until the rank has acted on it.
  std::uint64_t frame = 1;
  for (; a->stats().reconnects == 0 && frame < 100000; ++frame) {
    put_frame(*a, static_cast<std::int64_t>(frame), fl);
    std::this_thread::sleep_for(milliseconds(2));
  }
  ASSERT_EQ(a->stats().reconnects, 1u);
  const std::uint64_t again = frame - 1;  // the frame the Hello was said again before
  put_frame(*a, static_cast<std::int64_t>(frame), fl);
  a->close();
  const auto s = without_heartbeats(story(server.messages()));
  const auto at = std::find(s.begin(), s.end(), "hello again before " + std::to_string(again));
  ASSERT_NE(at, s.end()) << ::testing::PrintToString(s);
  const std::vector<std::string> want{"hello again before " + std::to_string(again),
                                      "config",
                                      "dens " + std::to_string(again),
                                      "mask " + std::to_string(again) + " whole",
                                      "end " + std::to_string(again),
                                      "dens " + std::to_string(again + 1),
                                      "mask " + std::to_string(again + 1) + " unchanged",
                                      "end " + std::to_string(again + 1),
                                      "bye"};
  EXPECT_EQ(std::vector<std::string>(at, s.end()), want) << ::testing::PrintToString(s);
  EXPECT_EQ(std::count(s.begin(), s.end(), "config"), 2) << "once at open, once when asked";
  EXPECT_EQ(s[0], "hello");
  EXPECT_EQ(s[1], "config");
  EXPECT_EQ(s[3], "mask 0 whole");
  for (std::uint64_t f = 1; f < again; ++f)
    EXPECT_NE(std::find(s.begin(), s.end(), "mask " + std::to_string(f) + " unchanged"), s.end()) << f;
  EXPECT_EQ(a->stats().frames_produced, again + 2);
}

// The server's process goes and another binds the same endpoint (a restart, or a second server that
// replaces the first): the DEALER's connection is made again, the rank says Hello on it before its next
// frame, and what each server instance confirmed adds up.
TEST(AdaptorResync, ASecondServerOnTheSameEndpointHearsHelloConfigAndWholeMasks) {
  TempDir dir;
  auto first = std::make_unique<FakeServer>(FakeServer::Answer::Povstream, true, "tcp://127.0.0.1:*", 11);
  const std::string endpoint = first->endpoint();
  auto a = open_resync(dir, endpoint, /*heartbeat=*/0.2, /*timeout=*/2);
  auto fl = channel_flags<std::uint16_t>();
  std::uint64_t frame = 0;
  for (; frame < 5; ++frame) put_frame(*a, static_cast<std::int64_t>(frame), fl);
  for (int i = 0; i < 30000 && a->stats().frames_delivered < 5; ++i)
    std::this_thread::sleep_for(milliseconds(2));
  ASSERT_EQ(a->stats().frames_delivered, 5u) << "the first server confirmed its frames";
  testing::internal::CaptureStderr();
  first.reset();  // its socket closes: the connection is lost
  FakeServer second(FakeServer::Answer::Povstream, true, endpoint, 22);
  for (; a->stats().reconnects == 0 && frame < 100000; ++frame) {
    put_frame(*a, static_cast<std::int64_t>(frame), fl);
    std::this_thread::sleep_for(milliseconds(5));
  }
  ASSERT_EQ(a->stats().reconnects, 1u);
  const std::uint64_t again = frame - 1;
  for (int i = 0; i < 3; ++i, ++frame) put_frame(*a, static_cast<std::int64_t>(frame), fl);
  a->close();
  const std::string log = testing::internal::GetCapturedStderr();
  const auto s = without_heartbeats(story(second.messages()));
  const auto at = std::find(s.begin(), s.end(), "hello again before " + std::to_string(again));
  ASSERT_NE(at, s.end()) << ::testing::PrintToString(s);
  ASSERT_GE(s.end() - at, 6) << ::testing::PrintToString(s);
  EXPECT_EQ(at[1], "config");
  EXPECT_EQ(at[2], "dens " + std::to_string(again));
  EXPECT_EQ(at[3], "mask " + std::to_string(again) + " whole");
  EXPECT_EQ(s.back(), "bye");
  // The second server counts from 0: delivered = the first one's 5 + what the second one confirmed.
  std::uint64_t second_count = 0;
  for (const auto& m : second.messages()) {
    const auto h = header_of(m[0]);
    if (h.has_end_of_frame() && !h.end_of_frame().dropped()) ++second_count;
  }
  EXPECT_EQ(a->stats().frames_delivered, 5u + second_count);
  EXPECT_GE(second_count, 4u);
  EXPECT_NE(log.find("server restarted or replaced (instance 0000000000000016, was 000000000000000b)"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("said Hello again and sent the Config before frame " + std::to_string(again)),
            std::string::npos)
      << log;
}

// The server goes away after the last frame and another one takes the endpoint while the rank closes. No
// frame follows that would say Hello again before it, so close does: Hello, Config and Bye reach the new
// server, which answers the Bye. Close waits for the new server longer than it waits for one that never
// answered (a second without progress): while the connection is down it waits up to close_timeout.
TEST(AdaptorResync, AServerThatReplacesTheOldOneWhileTheRankClosesHearsHelloConfigAndBye) {
  TempDir dir;
  auto first = std::make_unique<FakeServer>(FakeServer::Answer::Povstream, true, "tcp://127.0.0.1:*", 11);
  const std::string endpoint = first->endpoint();
  auto a = open_resync(dir, endpoint, /*heartbeat=*/0.2, /*timeout=*/2);
  auto fl = channel_flags<std::uint16_t>();
  for (std::int64_t frame = 0; frame < 3; ++frame) put_frame(*a, frame, fl);
  for (int i = 0; i < 30000 && a->stats().frames_delivered < 3; ++i)
    std::this_thread::sleep_for(milliseconds(2));
  ASSERT_EQ(a->stats().frames_delivered, 3u) << "the first server confirmed its frames";
  testing::internal::CaptureStderr();
  first.reset();  // its socket closes: the connection is lost
  for (int i = 0; i < 30000 && a->stats().server_alive == 1; ++i)
    std::this_thread::sleep_for(milliseconds(2));
  ASSERT_EQ(a->stats().server_alive, 0) << "the rank did not notice that the connection was lost";
  std::thread closing([&] { a->close(); });
  // Longer than close waits without progress for a server that never answered.
  std::this_thread::sleep_for(milliseconds(1500));
  std::optional<FakeServer> second;
  second.emplace(FakeServer::Answer::Restarted, true, endpoint, 22);
  closing.join();
  const std::string log = testing::internal::GetCapturedStderr();
  const auto s = without_heartbeats(story(second->messages()));
  EXPECT_EQ(s, (std::vector<std::string>{"bye", "hello again before 3", "config", "bye"}))
      << "(the first Bye waited in the socket for a connection; the new server knows the run from the second "
         "Hello) "
      << ::testing::PrintToString(s);
  EXPECT_NE(log.find("said Hello again and sent the Config while closing, before frame 3 (the connection was "
                     "made again)"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("closed: 3 frames produced, 3 sent, 3 delivered (acknowledged by the server), 0 dropped; "
                     "said Hello again 1 time(s), 2 server instance(s)"),
            std::string::npos)
      << log;
  EXPECT_EQ(log.find("did not confirm"), std::string::npos) << log;
}

// A server that takes frames and never answers is gone after server_timeout: said once, reported in the
// stats; the solver goes on (nothing waits for an answer) and close returns.
TEST(AdaptorResync, AServerThatNeverAnswersIsGoneAfterServerTimeout) {
  FakeServer server(FakeServer::Answer::Never);
  TempDir dir;
  auto a = open_resync(dir, server.endpoint(), /*heartbeat=*/0.1, /*timeout=*/0.3);
  auto fl = channel_flags<std::uint16_t>();
  testing::internal::CaptureStderr();
  std::int64_t step = 0;
  for (; a->stats().server_alive == 1 && step < 100000; ++step) {
    put_frame(*a, step, fl);
    std::this_thread::sleep_for(milliseconds(5));
  }
  EXPECT_EQ(a->stats().server_alive, 0);
  for (int i = 0; i < 5; ++i) put_frame(*a, step++, fl);
  a->close();
  const std::string log = testing::internal::GetCapturedStderr();
  EXPECT_EQ(lines_with(log, "server gone: no answer from " + server.endpoint()).size(), 1u) << log;
  EXPECT_TRUE(lines_with(log, "server back").empty()) << log;
  EXPECT_EQ(a->stats().reconnects, 0u);
  const auto s = story(server.messages());
  EXPECT_EQ(std::count(s.begin(), s.end(), "end " + std::to_string(step - 1)), 1);
}

// A quiet rank (no frames) still sends Heartbeats, and a live server keeps it alive.
TEST(AdaptorResync, AQuietRankSendsHeartbeatsAndStaysAlive) {
  FakeServer server;
  TempDir dir;
  auto a = open_resync(dir, server.endpoint(), /*heartbeat=*/0.05, /*timeout=*/5);
  auto fl = channel_flags<std::uint16_t>();
  put_frame(*a, 0, fl);
  for (int i = 0; i < 60000; ++i) {
    const auto s = story(server.messages());
    if (std::count(s.begin(), s.end(), "heartbeat") >= 3) break;
    std::this_thread::sleep_for(milliseconds(1));
  }
  EXPECT_EQ(a->stats().server_alive, 1);
  a->close();
  const auto s = story(server.messages());
  EXPECT_GE(std::count(s.begin(), s.end(), "heartbeat"), 3) << ::testing::PrintToString(s);
  for (const auto& m : server.messages()) {
    const auto h = header_of(m[0]);
    if (!h.has_heartbeat()) continue;
    EXPECT_EQ(m.size(), 1u) << "a Heartbeat is its header alone";
    EXPECT_EQ(h.rank(), 0u);
    EXPECT_EQ(h.run_id(), header_of(server.messages()[0][0]).run_id());
  }
}
