// What the adaptor counts as delivered and what close says: the server's Acks, and every way of pointing a
// rank at something that is not a povstream server (nothing, another TCP service, an older server, a
// ROUTER that never answers or never confirms the end, Acks of another run).
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "adaptor_support.hpp"

using namespace povstream::adaptor::test;
using namespace std::chrono;

namespace {

// A TCP service that is not povstream (what a user hits with a wrong port): it accepts, greets with an
// SSH banner, and reads and discards whatever comes.
class ForeignListener {
 public:
  ForeignListener() {
    fd_ = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof a;
    if (fd_ < 0 || bind(fd_, reinterpret_cast<sockaddr*>(&a), len) != 0 || listen(fd_, 16) != 0 ||
        getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len) != 0)
      throw std::runtime_error("ForeignListener: cannot listen on loopback");
    endpoint_ = "tcp://127.0.0.1:" + std::to_string(ntohs(a.sin_port));
    thread_ = std::thread([this] { loop(); });
  }
  ~ForeignListener() {
    stop_ = true;
    thread_.join();
    ::close(fd_);
  }
  const std::string& endpoint() const { return endpoint_; }
  int accepted() const { return accepted_; }

 private:
  void loop() {
    std::vector<pollfd> fds{{fd_, POLLIN, 0}};
    while (!stop_) {
      if (poll(fds.data(), fds.size(), 20) <= 0) continue;
      for (std::size_t i = 1; i < fds.size(); ++i)
        if (fds[i].revents & (POLLIN | POLLHUP | POLLERR)) {
          char buf[4096];
          if (read(fds[i].fd, buf, sizeof buf) <= 0) fds[i].events = 0;
        }
      if (fds[0].revents & POLLIN) {
        const int c = accept(fd_, nullptr, nullptr);
        if (c >= 0) {
          const char banner[] = "SSH-2.0-OpenSSH_9.6\r\n";
          (void)!write(c, banner, sizeof banner - 1);
          fds.push_back({c, POLLIN, 0});
          ++accepted_;
        }
      }
    }
    for (std::size_t i = 1; i < fds.size(); ++i) ::close(fds[i].fd);
  }
  int fd_ = -1;
  std::string endpoint_;
  std::atomic<bool> stop_{false};
  std::atomic<int> accepted_{0};
  std::thread thread_;
};

}  // namespace

// Delivered frames are the ones the server counted that were not dropped; the counts follow the server's
// Acks during the run, read by the courier.
TEST(Adaptor, DeliveredCountsFollowTheServersAcksAndLeaveDroppedFramesOut) {
  FakeServer server(FakeServer::Answer::Povstream, /*ack_every_frame=*/true);
  TempDir dir;
  // A queue of 1000 bytes: the velocity slice (24 doubles) fits, the whole density (192 doubles) never.
  auto a = open_adaptor(dir, server.endpoint(), 1000.0 / (1 << 20));
  Velocity u = moving_velocity();
  std::vector<double> rho(Velocity::nx * Velocity::ny * Velocity::nz, 1.0);
  povstream_patch pr;
  const int lo[3] = {1, 1, 1}, hi[3] = {8, 6, 4};
  povstream_patch_contiguous(&pr, lo, hi, 1, rho.data(), POVSTREAM_FLOAT64, 1, 1);
  testing::internal::CaptureStderr();
  for (int f = 0; f < 6; ++f) {
    // Hello, Config and the last frame are on the network before the next frame is measured against the
    // queue (bounded wait, no timing).
    const auto drained = steady_clock::now() + seconds(60);
    while (a->stats().bytes_in_flight > 0 && steady_clock::now() < drained)
      std::this_thread::sleep_for(milliseconds(2));
    ASSERT_TRUE(a->begin_frame(5 * f));
    if (f % 3 == 2)
      a->put_field("FIELD_DENS", pr);  // frames 2 and 5: dropped
    else
      a->put_field("FIELD_VELOCITY", u.patch());
    a->end_frame();
    // The server has acknowledged this frame: wait for the courier to read the Ack (bounded, no timing).
    const std::uint64_t want = f + 1 - (f >= 2) - (f >= 5);
    const auto deadline = steady_clock::now() + seconds(60);
    while (a->stats().frames_delivered < want && steady_clock::now() < deadline)
      std::this_thread::sleep_for(milliseconds(2));
    ASSERT_EQ(a->stats().frames_delivered, want) << "frame " << f;
  }
  a->close();
  const std::string log = testing::internal::GetCapturedStderr();
  const auto st = a->stats();
  EXPECT_EQ(st.frames_produced, 6u);
  EXPECT_EQ(st.frames_dropped, 2u);
  EXPECT_EQ(st.frames_delivered, 4u);
  EXPECT_EQ(lines_with(
                log, "closed: 6 frames produced, 4 sent, 4 delivered (acknowledged by the server), 2 dropped")
                .size(),
            1u)
      << log;
}

namespace {

// What a user sees pointed at the wrong place: close says nothing was delivered and warns, on one line.
void expect_never_answered(const std::string& endpoint, const std::string& seen) {
  TempDir dir;
  auto a = open_adaptor(dir, endpoint);
  Velocity u = moving_velocity();
  for (int f = 0; f < 2; ++f) {
    ASSERT_TRUE(a->begin_frame(5 * f));
    a->put_field("FIELD_VELOCITY", u.patch());
    EXPECT_EQ(a->end_frame(), povstream::FrameStatus::Ok);
  }
  testing::internal::CaptureStderr();
  a->close();
  const std::string log = testing::internal::GetCapturedStderr();
  EXPECT_EQ(a->stats().frames_delivered, 0u);
  const auto warnings = lines_with(log, "warning");
  ASSERT_EQ(warnings.size(), 1u) << log;
  EXPECT_NE(warnings[0].find("[povstream adaptor rank 0] warning: the server at " + endpoint +
                             " never answered: 2 frames produced, 2 sent, 0 delivered, 0 dropped (" + seen +
                             "; is a povstream server listening there?)"),
            std::string::npos)
      << log;
  EXPECT_TRUE(lines_with(log, "closed:").empty()) << log;
}

// What close says of a peer that accepted the connection but never completed a ZeroMQ handshake: the same
// whichever way each attempt failed (the peer hanging up before or after its reason was read).
const std::string kNotARouter =
    "a connection was accepted, but not by a ZeroMQ ROUTER that lets this rank in: another kind of socket, "
    "or a server that requires CURVE (serve --key), which wants server_key and client_key here";

}  // namespace

TEST(Adaptor, CloseWarnsThatNothingWasDeliveredToATcpServiceThatIsNotPovstream) {
  ForeignListener foreign;
  expect_never_answered(foreign.endpoint(), kNotARouter);
  EXPECT_GE(foreign.accepted(), 1) << "the adaptor never connected to the listener";
}

TEST(Adaptor, CloseWarnsThatNothingWasDeliveredWhenNothingListens) {
  expect_never_answered(unused_endpoint(), "no connection could be made");
}

// A povstream server of protocol 1 (a PULL socket): the handshake fails, nothing is delivered.
TEST(Adaptor, CloseWarnsThatNothingWasDeliveredToAnOlderServer) {
  zmq::context_t ctx;
  zmq::socket_t pull(ctx, zmq::socket_type::pull);
  pull.set(zmq::sockopt::linger, 0);
  pull.bind("tcp://127.0.0.1:*");
  TempDir dir;
  const std::string endpoint = pull.get(zmq::sockopt::last_endpoint);
  auto a = open_adaptor(dir, endpoint);
  ASSERT_TRUE(a->begin_frame(0));
  a->end_frame();
  testing::internal::CaptureStderr();
  a->close();
  const std::string log = testing::internal::GetCapturedStderr();
  EXPECT_EQ(a->stats().frames_delivered, 0u);
  EXPECT_EQ(lines_with(log, "warning: the server at " + endpoint +
                                " never answered: 1 frames produced, 1 sent, 0 delivered, 0 dropped (" +
                                kNotARouter + "; is a povstream server listening there?)")
                .size(),
            1u)
      << log;
}

// A ZeroMQ ROUTER that reads everything and never answers: still nothing is delivered.
TEST(Adaptor, CloseWarnsThatNothingWasDeliveredToARouterThatNeverAnswers) {
  FakeServer server(FakeServer::Answer::Never);
  TempDir dir;
  auto a = open_adaptor(dir, server.endpoint());
  ASSERT_TRUE(a->begin_frame(0));
  a->end_frame();
  testing::internal::CaptureStderr();
  a->close();
  const std::string log = testing::internal::GetCapturedStderr();
  EXPECT_EQ(a->stats().frames_delivered, 0u);
  const auto warnings = lines_with(log, "warning");
  ASSERT_EQ(warnings.size(), 1u) << log;
  EXPECT_NE(
      warnings[0].find("never answered: 1 frames produced, 1 sent, 0 delivered, 0 dropped (a ZeroMQ ROUTER "
                       "accepted the connection but never answered; is a povstream server listening "
                       "there?)"),
      std::string::npos)
      << log;
}

// A server that answered during the run but not Bye: what it confirmed counts, the rest is said to be
// unconfirmed.
TEST(Adaptor, CloseWarnsWhenTheServerDoesNotConfirmTheEnd) {
  FakeServer server(FakeServer::Answer::NoBye, /*ack_every_frame=*/true);
  TempDir dir;
  auto a = open_adaptor(dir, server.endpoint());
  Velocity u = moving_velocity();
  ASSERT_TRUE(a->begin_frame(0));
  a->put_field("FIELD_VELOCITY", u.patch());
  a->end_frame();
  const auto deadline = steady_clock::now() + seconds(60);
  while (a->stats().frames_delivered < 1 && steady_clock::now() < deadline)
    std::this_thread::sleep_for(milliseconds(2));
  ASSERT_TRUE(a->begin_frame(5));
  a->end_frame();
  testing::internal::CaptureStderr();
  a->close();
  const std::string log = testing::internal::GetCapturedStderr();
  const auto st = a->stats();
  EXPECT_GE(st.frames_delivered, 1u);
  const auto warnings = lines_with(log, "warning");
  ASSERT_EQ(warnings.size(), 1u) << log;
  EXPECT_NE(warnings[0].find("closed: 2 frames produced, 2 sent, " + std::to_string(st.frames_delivered) +
                             " delivered (acknowledged by the server), 0 dropped; the server at " +
                             server.endpoint() + " did not confirm the rest"),
            std::string::npos)
      << log;
}

// An answer that is not for this run counts for nothing, and close says so.
TEST(Adaptor, AcksOfAnotherRunAreIgnored) {
  FakeServer server(FakeServer::Answer::WrongRun);
  TempDir dir;
  auto a = open_adaptor(dir, server.endpoint());
  ASSERT_TRUE(a->begin_frame(0));
  a->end_frame();
  testing::internal::CaptureStderr();
  a->close();
  const std::string log = testing::internal::GetCapturedStderr();
  EXPECT_EQ(a->stats().frames_delivered, 0u);
  const auto warnings = lines_with(log, "warning");
  ASSERT_EQ(warnings.size(), 1u) << log;
  EXPECT_NE(warnings[0].find("never answered: 1 frames produced, 1 sent, 0 delivered"), std::string::npos)
      << log;
  EXPECT_NE(warnings[0].find("2 messages from the server ignored (an Ack of another run)"), std::string::npos)
      << log;
}
