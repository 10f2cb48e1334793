// adaptor/src/sender.cpp: the buffer pool and the courier, against a real PULL socket.
#include "sender.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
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

class Peer {
 public:
  Peer() : pull_(ctx_, zmq::socket_type::pull) {
    pull_.set(zmq::sockopt::rcvtimeo, 60000);  // bounds a hang only
    pull_.set(zmq::sockopt::linger, 0);
    pull_.bind("tcp://127.0.0.1:*");
    endpoint_ = pull_.get(zmq::sockopt::last_endpoint);
  }
  const std::string& endpoint() const { return endpoint_; }
  std::vector<zmq::message_t> receive() {
    std::vector<zmq::message_t> parts;
    if (!zmq::recv_multipart(pull_, std::back_inserter(parts))) ADD_FAILURE() << "nothing received in 60 s";
    return parts;
  }

 private:
  zmq::context_t ctx_{1};
  zmq::socket_t pull_;
  std::string endpoint_;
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

}  // namespace
