// adaptor/src/sender.cpp: the buffer pool and the courier, against a real ROUTER socket (the server's).
#include "sender.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <mutex>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

namespace {

using povstream::adaptor::Bulk;
using povstream::adaptor::Sender;
using namespace std::chrono;

Bulk filled(Sender& s, std::size_t n, char c) {
  Bulk b = s.allocate(n);
  std::memset(b.data(), c, n);
  return b;
}

// Headers differ by a few bytes from frame to frame; each size must find a pooled buffer, or the pool
// fills with buffers that never fit again and evicts the large ones (a fresh mapping every frame).
TEST(SenderPool, BuffersOfNearbySizesAreReusedAndLargeOnesStayPooled) {
  Sender s("tcp://127.0.0.1:9", std::size_t(256) << 20);  // nobody listens: nothing is sent here
  Bulk big = s.allocate(std::size_t(2) << 20);
  std::uint8_t* const big_data = big.data();
  for (int i = 0; i < 1000; ++i) {
    Bulk header = s.allocate(17 + i % 300);
    Bulk other = s.allocate(3 + i % 20);
  }
  EXPECT_LE(s.pooled(), 4u) << "small buffers of nearby sizes were not reused";
  big = Bulk();  // released: back to the pool
  EXPECT_LE(s.pooled(), 5u);
  Bulk again = s.allocate((std::size_t(2) << 20) - 100);
  EXPECT_EQ(again.data(), big_data) << "the large buffer was not kept";
}

TEST(SenderPool, ABufferIsNotReusedForARequestLessThanHalfItsSize) {
  Sender s("tcp://127.0.0.1:9", std::size_t(256) << 20);
  std::uint8_t* large;
  {
    Bulk b = s.allocate(std::size_t(4) << 20);
    large = b.data();
  }
  Bulk small = s.allocate(std::size_t(1) << 20);
  EXPECT_NE(small.data(), large);
}

// The server's end: a ROUTER; every message arrives behind the sender's routing id, answers go back by it.
class Peer {
 public:
  Peer() : router_(ctx_, zmq::socket_type::router) {
    router_.set(zmq::sockopt::rcvtimeo, 60000);  // bounds a hang only
    router_.set(zmq::sockopt::linger, 0);
    router_.bind("tcp://127.0.0.1:*");
    endpoint_ = router_.get(zmq::sockopt::last_endpoint);
  }
  const std::string& endpoint() const { return endpoint_; }
  // The parts of the next message, without the routing id.
  std::vector<zmq::message_t> receive() {
    std::vector<zmq::message_t> parts;
    if (!zmq::recv_multipart(router_, std::back_inserter(parts))) {
      ADD_FAILURE() << "nothing received in 60 s";
      return parts;
    }
    id_ = parts[0].to_string();
    parts.erase(parts.begin());
    return parts;
  }
  // Answers the sender of the last message received.
  void answer(const std::string& head, const std::string& more = "") {
    router_.send(zmq::buffer(id_), zmq::send_flags::sndmore);
    if (more.empty()) {
      router_.send(zmq::buffer(head));
    } else {
      router_.send(zmq::buffer(head), zmq::send_flags::sndmore);
      router_.send(zmq::buffer(more));
    }
  }

 private:
  zmq::context_t ctx_{1};
  zmq::socket_t router_;
  std::string endpoint_, id_;
};

TEST(SenderCourier, DeliversEveryMessageInOrderWithItsBulkAndCreditsTheBytes) {
  Peer peer;
  Sender s(peer.endpoint(), std::size_t(64) << 20);
  constexpr int kMessages = 200;
  for (int i = 0; i < kMessages; ++i) {
    const std::string head = "message " + std::to_string(i);
    Bulk h = s.allocate(head.size());
    std::memcpy(h.data(), head.data(), head.size());
    if (i % 3 == 0)
      s.send(std::move(h));
    else
      s.send(std::move(h), filled(s, 1000 + 997 * i, static_cast<char>('a' + i % 26)));
  }
  EXPECT_GT(s.in_flight(), 0u);  // counted from the hand-over on
  for (int i = 0; i < kMessages; ++i) {
    auto parts = peer.receive();
    ASSERT_EQ(parts.size(), i % 3 == 0 ? 1u : 2u) << "message " << i;
    EXPECT_EQ(parts[0].to_string(), "message " + std::to_string(i));
    if (i % 3 != 0) {
      ASSERT_EQ(parts[1].size(), 1000u + 997 * i);
      const auto* p = static_cast<const char*>(parts[1].data());
      EXPECT_EQ(p[0], 'a' + i % 26);
      EXPECT_EQ(p[parts[1].size() - 1], 'a' + i % 26);
    }
  }
  // Generous limits: they only bound a hang (the waits end as soon as the buffers are released).
  const auto deadline = steady_clock::now() + seconds(60);
  while (s.in_flight() > 0 && steady_clock::now() < deadline) std::this_thread::sleep_for(milliseconds(1));
  EXPECT_EQ(s.in_flight(), 0u);
  EXPECT_EQ(s.refused(), 0u);
  EXPECT_TRUE(s.flush_and_close(seconds(60), seconds(60)));
}

// Nothing sent may be lost at close: what the courier has not moved yet goes out before the socket closes.
TEST(SenderCourier, CloseRightAfterSendStillDelivers) {
  Peer peer;
  {
    Sender s(peer.endpoint(), std::size_t(64) << 20);
    s.send(filled(s, 10, 'h'), filled(s, std::size_t(3) << 20, 'x'));
    EXPECT_TRUE(s.flush_and_close(seconds(60), seconds(60)));  // returns once delivered
  }
  auto parts = peer.receive();
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_EQ(parts[1].size(), std::size_t(3) << 20);
}

TEST(SenderCourier, WithoutPeerCloseGivesUpAfterTheStall) {
  Sender s("tcp://127.0.0.1:9", std::size_t(64) << 20);
  s.send(filled(s, 10, 'h'), filled(s, 1 << 20, 'x'));
  // It gives up when nothing moved for the stall time (0.2 s), long before the total (10 min).
  const auto t0 = steady_clock::now();
  EXPECT_FALSE(s.flush_and_close(minutes(10), milliseconds(200)));
  EXPECT_LT(steady_clock::now() - t0, minutes(2));
}

// The courier reads the peer's answers while it runs: part 0 of each goes to the inbox, in order, and
// close can wait for one.
TEST(SenderCourier, HandsThePeersAnswersToTheInboxAndCloseWaitsForTheLastOne) {
  Peer peer;
  std::mutex mutex;
  std::vector<std::string> inbox;
  Sender s(peer.endpoint(), std::size_t(64) << 20, [&](const std::uint8_t* d, std::size_t n) {
    std::lock_guard<std::mutex> lock(mutex);
    inbox.emplace_back(reinterpret_cast<const char*>(d), n);
  });
  auto inbox_size = [&] {
    std::lock_guard<std::mutex> lock(mutex);
    return inbox.size();
  };
  s.send(filled(s, 5, 'a'));
  ASSERT_EQ(peer.receive().size(), 1u);
  peer.answer("first", "a second part, not for the inbox");
  peer.answer("second");
  const auto deadline = steady_clock::now() + seconds(60);
  while (inbox_size() < 2 && steady_clock::now() < deadline) std::this_thread::sleep_for(milliseconds(1));
  EXPECT_EQ(s.received(), 2u);
  {
    std::lock_guard<std::mutex> lock(mutex);
    EXPECT_EQ(inbox, (std::vector<std::string>{"first", "second"}));
  }
  // The last message, answered from another thread once it arrived: close waits for that answer.
  s.send(filled(s, 3, 'z'));
  std::thread answering([&] {
    if (peer.receive().size() == 1) peer.answer("bye");
  });
  EXPECT_TRUE(s.flush_and_close(seconds(60), seconds(60), [&] { return inbox_size() == 3; }));
  answering.join();
  EXPECT_EQ(inbox_size(), 3u);
}

// Everything drained but no answer: close gives up after the stall and says it did not get one.
TEST(SenderCourier, CloseGivesUpWithoutTheAnswerItWaitsFor) {
  Peer peer;
  Sender s(peer.endpoint(), std::size_t(64) << 20);
  s.send(filled(s, 10, 'h'));
  ASSERT_EQ(peer.receive().size(), 1u);
  EXPECT_FALSE(s.flush_and_close(seconds(60), milliseconds(200), [] { return false; }));
}

}  // namespace
