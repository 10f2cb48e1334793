// A K-process server job (issue 23): the front, the endpoint the rank is configured with, answers its
// Hello with Ack.redirect; the rank then speaks to the server named there from its first frame on (what
// followed the Hello waited in the courier for the answer), each connection's stream starting with a
// Hello, and returns to the front when that server is lost.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "adaptor_support.hpp"

using namespace povstream::adaptor::test;
using namespace std::chrono;

namespace {

// Rank 0 of two, keeping what it broadcast at open for a rank 1 opened after it in this process.
class RecordingComm final : public povstream::adaptor::Comm {
 public:
  explicit RecordingComm(std::vector<std::string>& said) : said_(said) {}
  int rank() const override { return 0; }
  int size() const override { return 2; }
  void broadcast(std::string& data, int) override { said_.push_back(data); }

 private:
  std::vector<std::string>& said_;
};

// Rank 1 of two, hearing what a RecordingComm's rank 0 broadcast.
class ReplayComm final : public povstream::adaptor::Comm {
 public:
  explicit ReplayComm(std::vector<std::string> said) : said_(std::move(said)) {}
  int rank() const override { return 1; }
  int size() const override { return 2; }
  void broadcast(std::string& data, int) override { data = said_.at(next_++); }

 private:
  std::vector<std::string> said_;
  std::size_t next_ = 0;
};

// Frames until the rank has moved (`moved` holds after a frame); returns the number of the frame the
// Hello of the move was said before. `slowest` gets the longest frame (begin to end) meanwhile.
template <class Moved>
std::uint64_t frames_until(povstream::Adaptor& a, std::uint64_t& frame, Flags<std::uint16_t>& fl,
                           const Moved& moved, duration<double>* slowest = nullptr) {
  for (; !moved() && frame < 100000; ++frame) {
    const auto t0 = steady_clock::now();
    put_frame(a, static_cast<std::int64_t>(frame), fl);
    if (slowest) *slowest = std::max<duration<double>>(*slowest, steady_clock::now() - t0);
    std::this_thread::sleep_for(milliseconds(2));
  }
  return frame - 1;
}

// Frames 0 .. n-1, a few milliseconds apart, then close.
void frames_then_close(povstream::Adaptor& a, std::uint64_t n) {
  auto fl = channel_flags<std::uint16_t>();
  for (std::uint64_t f = 0; f < n; ++f) {
    put_frame(a, static_cast<std::int64_t>(f), fl);
    std::this_thread::sleep_for(milliseconds(2));
  }
  a.close();
}

// A rank's part of frames `from` .. `to` as a server hears it after a Hello said before `from` (the
// first Hello when `from` is 0): the Hello (rank 0: with its Config), whole masks in the first frame,
// unchanged ones after, then Bye.
std::vector<std::string> heard_from(std::uint64_t from, std::uint64_t to, bool config) {
  std::vector<std::string> s{from == 0 ? "hello" : "hello again before " + std::to_string(from)};
  if (config) s.push_back("config");
  for (std::uint64_t f = from; f <= to; ++f) {
    s.push_back("dens " + std::to_string(f));
    s.push_back("mask " + std::to_string(f) + (f == from ? " whole" : " unchanged"));
    s.push_back("end " + std::to_string(f));
  }
  s.push_back("bye");
  return s;
}

// The frame a message of a story is about, or -1 (hello, config, bye).
long long frame_of(const std::string& m) {
  const auto space = m.rfind(' ');
  if (m.rfind("dens ", 0) == 0 || m.rfind("end ", 0) == 0) return std::stoll(m.substr(space + 1));
  if (m.rfind("mask ", 0) == 0) return std::stoll(m.substr(5, m.find(' ', 5) - 5));
  return -1;
}

// What the front heard of a rank sent elsewhere at its first Hello: that Hello, nothing else.
void expect_only_the_hello(const std::vector<std::string>& front) {
  EXPECT_EQ(front, std::vector<std::string>{"hello"}) << ::testing::PrintToString(front);
}

// How long the courier holds what follows a Hello at the front for its answer (adaptor/src/courier.hpp).
constexpr milliseconds kAnswerHold{2000};

struct DebugLog {
  DebugLog() { setenv("POVSTREAM_ADAPTOR_LOG", "debug", 1); }
  ~DebugLog() { unsetenv("POVSTREAM_ADAPTOR_LOG"); }
};

}  // namespace

// Rank 0 is sent to a second server at its first Hello: that one hears Hello, Config, every frame from
// frame 0 on with whole masks first, and the Bye; the front hears the Hello only.
TEST(AdaptorRedirect, Rank0SentElsewhereAtItsFirstHelloTakesAllItsFramesThere) {
  FakeServer front(FakeServer::Answer::Povstream, /*ack_every_frame=*/false, "tcp://127.0.0.1:*", 1);
  FakeServer second(FakeServer::Answer::Povstream, /*ack_every_frame=*/true, "tcp://127.0.0.1:*", 2);
  front.redirect(second.endpoint());
  TempDir dir;
  testing::internal::CaptureStderr();
  auto a = open_resync(dir, front.endpoint());
  frames_then_close(*a, 5);
  const std::string log = testing::internal::GetCapturedStderr();
  EXPECT_EQ(without_heartbeats(story(second.messages())), heard_from(0, 4, /*config=*/true));
  expect_only_the_hello(without_heartbeats(story(front.messages())));
  const povstream::FrameStats st = a->stats();
  EXPECT_EQ(st.redirects, 1u);
  EXPECT_EQ(st.reconnects, 0u) << "a redirect is not a reconnection";
  EXPECT_EQ(st.frames_delivered, 5u) << "what the second server confirmed";
  EXPECT_EQ(st.frames_dropped, 0u);
  EXPECT_TRUE(lines_with(log, "said Hello again").empty()) << "the courier made the move: " << log;
  EXPECT_TRUE(lines_with(log, "restarted or replaced").empty()) << "the second server is no restart: " << log;
}

// Rank 1 moves the same way, without a Config (only rank 0 sends it).
TEST(AdaptorRedirect, Rank1SentElsewhereAtItsFirstHelloTakesAllItsFramesThere) {
  FakeServer front(FakeServer::Answer::Povstream, false, "tcp://127.0.0.1:*", 1);
  FakeServer second(FakeServer::Answer::Povstream, true, "tcp://127.0.0.1:*", 2);
  front.redirect(second.endpoint());
  TempDir dir;
  std::vector<std::string> said;
  open_resync(dir, second.endpoint(), 1, 5, std::make_unique<RecordingComm>(said))->close();
  auto a = open_resync(dir, front.endpoint(), 1, 5, std::make_unique<ReplayComm>(said));
  ASSERT_EQ(a->rank(), 1);
  frames_then_close(*a, 5);
  EXPECT_EQ(without_heartbeats(story(second.messages(), 1)), heard_from(0, 4, /*config=*/false));
  expect_only_the_hello(without_heartbeats(story(front.messages(), 1)));
  EXPECT_TRUE(story(front.messages(), 0).empty());
  EXPECT_EQ(a->stats().frames_delivered, 5u);
}

// A front that answers the first Hello only after the courier stopped holding (kAnswerHold; here it is
// not up yet): the frames before its answer go to the front, which drops them, and the rank moves at its
// next Hello, said again before the next frame, as with any later redirect.
TEST(AdaptorRedirect, AFrontThatAnswersLateSendsTheRankElsewhereAtItsNextHello) {
  const std::string endpoint = unused_endpoint();
  TempDir dir;
  auto a = open_resync(dir, endpoint);
  auto fl = channel_flags<std::uint16_t>();
  std::uint64_t frame = 0;
  const auto opened = steady_clock::now();
  for (; steady_clock::now() - opened < kAnswerHold + milliseconds(300); ++frame) {
    put_frame(*a, static_cast<std::int64_t>(frame), fl);
    std::this_thread::sleep_for(milliseconds(20));
  }
  FakeServer second(FakeServer::Answer::Povstream, true, "tcp://127.0.0.1:*", 2);
  FakeServer front(FakeServer::Answer::Povstream, false, endpoint, 1);
  front.redirect(second.endpoint());
  const DebugLog debug;
  testing::internal::CaptureStderr();
  frames_until(*a, frame, fl, [&] { return a->stats().redirects > 0; });
  for (int i = 0; i < 3; ++i, ++frame) put_frame(*a, static_cast<std::int64_t>(frame), fl);
  a->close();
  const std::string log = testing::internal::GetCapturedStderr();
  EXPECT_EQ(a->stats().redirects, 1u);
  const auto there = without_heartbeats(story(second.messages()));
  ASSERT_FALSE(there.empty());
  const std::string prefix = "hello again before ";
  ASSERT_EQ(there[0].rfind(prefix, 0), 0u) << ::testing::PrintToString(there);
  const std::uint64_t away = std::stoull(there[0].substr(prefix.size()));
  EXPECT_EQ(there, heard_from(away, frame - 1, /*config=*/true));
  const auto f = without_heartbeats(story(front.messages()));
  ASSERT_FALSE(f.empty());
  EXPECT_EQ(f[0], "hello");
  EXPECT_EQ(std::count(f.begin(), f.end(), "dens 0"), 1) << "held, then sent to the front: "
                                                          << ::testing::PrintToString(f);
  for (const std::string& m : f) {
    EXPECT_NE(m.rfind("hello again", 0), 0u) << ::testing::PrintToString(f);
    EXPECT_NE(m, "bye") << ::testing::PrintToString(f);
    EXPECT_LT(frame_of(m), static_cast<long long>(away)) << m;
  }
  EXPECT_EQ(lines_with(log, "said Hello again and sent the Config to " + second.endpoint() + " before frame " +
                                std::to_string(away) + " (the server sent the rank there)")
                .size(),
            1u)
      << log;
}

// The server the rank was sent to dies: the rank returns to the front and says Hello there again (the
// front then assigns it anew; here it keeps it). The solver's calls never wait meanwhile.
TEST(AdaptorRedirect, TheSecondServerDyingSendsTheRankBackToTheFront) {
  FakeServer front(FakeServer::Answer::Povstream, true, "tcp://127.0.0.1:*", 1);
  auto second = std::make_unique<FakeServer>(FakeServer::Answer::Povstream, true, "tcp://127.0.0.1:*", 2);
  const std::string second_endpoint = second->endpoint();
  front.redirect(second_endpoint, /*hellos=*/1);
  TempDir dir;
  auto a = open_resync(dir, front.endpoint(), /*heartbeat=*/0.2, /*timeout=*/2);
  auto fl = channel_flags<std::uint16_t>();
  std::uint64_t frame = 0;
  for (; frame < 3; ++frame) put_frame(*a, static_cast<std::int64_t>(frame), fl);
  for (int i = 0; i < 30000 && a->stats().frames_delivered < frame; ++i)
    std::this_thread::sleep_for(milliseconds(1));
  ASSERT_EQ(a->stats().frames_delivered, frame) << "the second server confirmed every frame";
  EXPECT_EQ(a->stats().redirects, 1u);
  testing::internal::CaptureStderr();
  second.reset();  // its socket closes: the connection is lost
  duration<double> slowest{0};
  const std::uint64_t back = frames_until(
      *a, frame, fl, [&] { return a->stats().reconnects > 0; }, &slowest);
  ASSERT_EQ(a->stats().reconnects, 1u);
  for (int i = 0; i < 3; ++i, ++frame) put_frame(*a, static_cast<std::int64_t>(frame), fl);
  a->close();
  const std::string log = testing::internal::GetCapturedStderr();
  const auto s = without_heartbeats(story(front.messages()));
  ASSERT_FALSE(s.empty());
  EXPECT_EQ(s[0], "hello");
  const auto at = std::find(s.begin(), s.end(), "hello again before " + std::to_string(back));
  ASSERT_EQ(at, s.begin() + 1) << "nothing of the first frames at the front: " << ::testing::PrintToString(s);
  EXPECT_EQ(std::vector<std::string>(at, s.end()), heard_from(back, frame - 1, /*config=*/true));
  EXPECT_LT(slowest.count(), 0.5) << "a frame waited while the second server was down";
  EXPECT_EQ(a->stats().redirects, 1u);
  EXPECT_EQ(lines_with(log, "server gone: the connection to " + second_endpoint + " was lost").size(), 1u)
      << log;
  EXPECT_EQ(lines_with(log, "said Hello again and sent the Config before frame " + std::to_string(back) +
                                " (back to the front " + front.endpoint() +
                                ": the server the rank was sent to is lost), 1 time(s) so far")
                .size(),
            1u)
      << log;
}

// Sent to an endpoint where nothing listens: the frames go nowhere, as with a dead server, the solver
// never waits, and after server_timeout without an answer the rank returns to the front.
TEST(AdaptorRedirect, ARedirectToADeadEndpointReturnsToTheFrontAfterServerTimeout) {
  FakeServer front(FakeServer::Answer::Povstream, true, "tcp://127.0.0.1:*", 1);
  const std::string dead = unused_endpoint();
  front.redirect(dead, /*hellos=*/1);
  TempDir dir;
  constexpr double kTimeout = 0.5;
  testing::internal::CaptureStderr();
  const auto opened = steady_clock::now();
  auto a = open_resync(dir, front.endpoint(), /*heartbeat=*/0.1, kTimeout);
  auto fl = channel_flags<std::uint16_t>();
  std::uint64_t frame = 0;
  duration<double> slowest{0};
  const std::uint64_t back = frames_until(
      *a, frame, fl, [&] { return a->stats().reconnects > 0; }, &slowest);
  const duration<double> away_for = steady_clock::now() - opened;
  ASSERT_EQ(a->stats().reconnects, 1u);
  EXPECT_EQ(a->stats().redirects, 1u);
  frames_until(*a, frame, fl, [&] { return a->stats().server_alive == 1; });  // the front answers
  a->close();
  const std::string log = testing::internal::GetCapturedStderr();
  EXPECT_GE(away_for.count(), 0.9 * kTimeout);
  EXPECT_LT(slowest.count(), 0.5 * kTimeout) << "a frame waited for the dead endpoint";
  const auto s = without_heartbeats(story(front.messages()));
  ASSERT_FALSE(s.empty());
  EXPECT_EQ(s[0], "hello");
  const auto at = std::find(s.begin(), s.end(), "hello again before " + std::to_string(back));
  ASSERT_EQ(at, s.begin() + 1) << "the frames before went nowhere: " << ::testing::PrintToString(s);
  EXPECT_EQ(std::vector<std::string>(at, s.end()), heard_from(back, frame - 1, /*config=*/true));
  const povstream::FrameStats st = a->stats();
  EXPECT_EQ(st.frames_sent + st.frames_dropped, st.frames_produced);
  EXPECT_EQ(st.server_alive, 1);
  EXPECT_EQ(lines_with(log, "server gone: no answer from " + dead).size(), 1u) << log;
  EXPECT_EQ(lines_with(log, "server back: " + front.endpoint() + " answers again").size(), 1u) << log;
}

// A redirect to the endpoint in use (written either way) is no move: no Hello again, nothing counted.
TEST(AdaptorRedirect, ARedirectToTheEndpointInUseIsNoMove) {
  FakeServer server(FakeServer::Answer::Povstream, true);
  ASSERT_EQ(server.endpoint().rfind("tcp://", 0), 0u);
  server.redirect("tcp:" + server.endpoint().substr(6));
  TempDir dir;
  auto a = open_resync(dir, server.endpoint());
  frames_then_close(*a, 5);
  EXPECT_EQ(without_heartbeats(story(server.messages())), heard_from(0, 4, /*config=*/true));
  EXPECT_EQ(a->stats().redirects, 0u);
  EXPECT_EQ(a->stats().reconnects, 0u);
  EXPECT_EQ(a->stats().frames_delivered, 5u);
}

// An Ack that asks for the run again and redirects: the Hello of the move tells the new server the run;
// the rank says it once, there, and not again to the front.
TEST(AdaptorRedirect, AResendWithARedirectIsOneHelloAtTheNewServer) {
  FakeServer front(FakeServer::Answer::Povstream, false, "tcp://127.0.0.1:*", 1);
  FakeServer second(FakeServer::Answer::Povstream, true, "tcp://127.0.0.1:*", 2);
  front.redirect(second.endpoint(), -1, /*with_resend=*/true);
  TempDir dir;
  auto a = open_resync(dir, front.endpoint());
  frames_then_close(*a, 5);
  EXPECT_EQ(without_heartbeats(story(second.messages())), heard_from(0, 4, /*config=*/true));
  expect_only_the_hello(without_heartbeats(story(front.messages())));
  EXPECT_EQ(a->stats().redirects, 1u);
  EXPECT_EQ(a->stats().reconnects, 0u);
}
