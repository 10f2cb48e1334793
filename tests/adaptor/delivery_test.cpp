// adaptor/src/delivery.cpp: what the servers confirmed, over server instances (a server restarted or
// replaced mid-run counts from 0 again), and the server's request to hear the run again (Ack.resend).
#include "delivery.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "povstream.pb.h"

namespace {

using povstream::adaptor::Delivery;

constexpr std::uint64_t kRun = 0x1234abcd5678ef00ull;

std::string ack(std::uint64_t instance, std::uint64_t received, bool resend = false, bool bye = false,
                std::uint64_t run = kRun, std::uint32_t rank = 1) {
  povstream::wire::Header h;
  h.set_version(povstream::wire::VERSION_CURRENT);
  h.set_run_id(run);
  h.set_rank(rank);
  auto* a = h.mutable_ack();
  a->set_frames_received(received);
  a->set_instance(instance);
  a->set_resend(resend);
  a->set_bye(bye);
  a->set_server("delivery_test");
  return h.SerializeAsString();
}

void feed(Delivery& d, const std::string& m) {
  d.on_message(reinterpret_cast<const std::uint8_t*>(m.data()), m.size());
}

TEST(Delivery, AddsUpTheLastCountOfEveryServerInstance) {
  Delivery d(kRun, 1);
  feed(d, ack(7, 3));
  feed(d, ack(7, 10));
  EXPECT_EQ(d.frames_received(), 10u);
  EXPECT_EQ(d.instances(), 1u);
  // A restarted server (a new instance) counts from 0: what it confirms adds to the first one's.
  testing::internal::CaptureStderr();
  feed(d, ack(99, 0, /*resend=*/true));
  feed(d, ack(99, 4));
  const std::string log = testing::internal::GetCapturedStderr();
  EXPECT_EQ(d.frames_received(), 14u);
  EXPECT_EQ(d.instances(), 2u);
  EXPECT_NE(log.find("server restarted or replaced (instance 0000000000000063, was 0000000000000007)"),
            std::string::npos)
      << log;
  EXPECT_EQ(log.find("restarted", log.find("restarted") + 1), std::string::npos) << "said twice: " << log;
  // A third one, then a late Ack of the second: each instance's count is its highest, never less.
  feed(d, ack(5, 2));
  feed(d, ack(99, 3));
  EXPECT_EQ(d.frames_received(), 10u + 4u + 2u);
  feed(d, ack(99, 6, false, /*bye=*/true));
  EXPECT_EQ(d.frames_received(), 10u + 6u + 2u);
  EXPECT_TRUE(d.bye_answered());
  EXPECT_EQ(d.instances(), 3u);
}

TEST(Delivery, AServerWithoutAnInstanceIsOneInstance) {
  Delivery d(kRun, 1);
  feed(d, ack(0, 2));
  feed(d, ack(0, 5));
  EXPECT_EQ(d.frames_received(), 5u);
  EXPECT_EQ(d.instances(), 1u);
}

TEST(Delivery, AResendRequestIsTakenOnce) {
  Delivery d(kRun, 1);
  feed(d, ack(7, 3));
  EXPECT_FALSE(d.take_resend());
  feed(d, ack(7, 3, /*resend=*/true));
  EXPECT_TRUE(d.take_resend());
  EXPECT_FALSE(d.take_resend()) << "one request, one Hello";
  feed(d, ack(7, 3, true));
  feed(d, ack(7, 3, true));
  EXPECT_TRUE(d.take_resend());
  EXPECT_FALSE(d.take_resend()) << "requests before the rank acted on them are one";
}

// The requests still on their way when the rank says Hello again answer what it sent before that Hello:
// they are ignored until the server answers without asking (its answer to the Hello), then heard again.
TEST(Delivery, RequestsThatPrecedeTheAnswerToAHelloSaidAgainAreIgnored) {
  Delivery d(kRun, 1);
  feed(d, ack(7, 3, /*resend=*/true));
  ASSERT_TRUE(d.take_resend());
  d.said_hello_again();
  feed(d, ack(7, 3, true));
  feed(d, ack(7, 3, true));
  EXPECT_FALSE(d.take_resend()) << "requests for messages sent before the Hello said again";
  feed(d, ack(7, 3));  // the answer to the Hello
  feed(d, ack(7, 3, true));
  EXPECT_TRUE(d.take_resend()) << "a request after the answer to the Hello is a new one";
}

TEST(Delivery, AcksOfAnotherRunOrRankNeitherCountNorAskForResend) {
  Delivery d(kRun, 1);
  feed(d, ack(7, 9, true, false, kRun + 1));
  feed(d, ack(7, 9, true, false, kRun, /*rank=*/2));
  feed(d, "not protobuf at all \xff\xff");
  EXPECT_EQ(d.frames_received(), 0u);
  EXPECT_FALSE(d.answered());
  EXPECT_FALSE(d.take_resend());
  EXPECT_EQ(d.ignored(), 3u);
  EXPECT_EQ(d.instances(), 0u);
}

std::string redirect(std::uint64_t instance, const std::string& to, bool resend = false) {
  povstream::wire::Header h;
  h.ParseFromString(ack(instance, 0, resend));
  h.mutable_ack()->set_redirect(to);
  return h.SerializeAsString();
}

// A redirect goes to `follow` normalized; when the rank moves, a resend in the same Ack is the move's
// Hello, and the new server's instance is no restart.
TEST(Delivery, ARedirectIsFollowedAndItsServerIsNoRestart) {
  std::vector<std::string> followed;
  bool moves = true;
  Delivery d(kRun, 1, [&](const std::string& to) {
    followed.push_back(to);
    return moves;
  });
  testing::internal::CaptureStderr();
  feed(d, redirect(7, "tcp:b:5556", /*resend=*/true));
  EXPECT_EQ(followed, std::vector<std::string>{"tcp://b:5556"});
  EXPECT_FALSE(d.take_resend()) << "the move's Hello says the run to the new server";
  feed(d, ack(8, 2));  // the new server
  feed(d, ack(9, 1));  // a restart of it
  const std::string log = testing::internal::GetCapturedStderr();
  EXPECT_EQ(log.find("instance 0000000000000008"), std::string::npos) << log;
  EXPECT_NE(log.find("server restarted or replaced (instance 0000000000000009, was 0000000000000008)"),
            std::string::npos)
      << log;
  EXPECT_EQ(d.frames_received(), 3u);
  // Not moved (the endpoint in use): the request for the run stands.
  moves = false;
  feed(d, redirect(9, "tcp://c:1", /*resend=*/true));
  EXPECT_TRUE(d.take_resend());
  // Not an endpoint: not followed.
  testing::internal::CaptureStderr();
  feed(d, redirect(9, "nowhere"));
  EXPECT_NE(testing::internal::GetCapturedStderr().find("the server's redirect is not followed"),
            std::string::npos);
  EXPECT_EQ(followed.size(), 2u);
}

}  // namespace
