// The server in a thread, fed by hand-made ranks speaking wire v2 (wire_client.hpp) and by hostile raw
// ZeroMQ peers.
#include "povstream/server/server.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>
#include <zmq.hpp>

#include "povstream.pb.h"
#include "povstream/scene/df3.hpp"
#include "povstream/server/manifest.hpp"
#include "povstream/test/eventually.hpp"
#include "povstream/test/temp_dir.hpp"
#include "spdlog/sinks/ostream_sink.h"
#include "spdlog/spdlog.h"
#include "wire_client.hpp"

namespace fs = std::filesystem;
using namespace std::chrono;

using povstream::test::eventually;
using povstream::test::TempDir;

namespace {

class RunningServer {
 public:
  explicit RunningServer(const std::string& out, bool exit_after_run = true) {
    povstream::server::ServeOptions o;
    o.listen = "tcp://127.0.0.1:*";
    o.out = out;
    o.exit_after_run = exit_after_run;
    server_ = std::make_unique<povstream::server::Server>(o);
    endpoint_ = server_->bound_endpoint();
    thread_ = std::thread([this] {
      rc_ = server_->run(stop_);
      done_ = true;
    });
  }
  ~RunningServer() { stop(); }
  // Asks the server to stop (as SIGINT does) and waits for it.
  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  // Waits for the server to exit by itself (exit_after_run: every rank said goodbye). False if it is still
  // running after `limit`, which only guards against a hang: keep it far above what a loaded machine needs.
  bool join_within(milliseconds limit) {
    const auto end = steady_clock::now() + limit;
    while (!done_ && steady_clock::now() < end) std::this_thread::sleep_for(milliseconds(20));
    const bool by_itself = done_;
    stop();
    return by_itself;
  }
  int rc() const { return rc_; }  // run()'s return value, once it returned
  const std::string& endpoint() const { return endpoint_; }
  povstream::server::ServeCounters counters() const { return server_->counters(); }

 private:
  std::unique_ptr<povstream::server::Server> server_;
  std::string endpoint_;
  std::atomic<bool> stop_{false}, done_{false};
  std::thread thread_;
  std::atomic<int> rc_{-1};
};

// The server's log lines while it lives (spdlog's default logger, redirected).
class CapturedLog {
 public:
  CapturedLog() : previous_(spdlog::default_logger()) {
    auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(text_);
    spdlog::set_default_logger(std::make_shared<spdlog::logger>("captured", sink));
  }
  ~CapturedLog() { spdlog::set_default_logger(previous_); }
  std::string text() {
    spdlog::default_logger()->flush();
    return text_.str();
  }

 private:
  std::shared_ptr<spdlog::logger> previous_;
  std::ostringstream text_;
};

const char* kPrm = R"(
povray {
  spacing 1;
  layout %LAYOUT%;
  DensField { x L 0..'domainX'; y L 0..'domainY'; z L 2..3; field FIELD_DENS; range 0..10; precision 2; }
  camera { position L <3,2,20>; lookAt L <3,2,2>; pointlight { position L <3,2,20>; } }
}
)";

std::string prm_text(const std::string& layout) {
  std::string s = kPrm;
  s.replace(s.find("%LAYOUT%"), 8, layout);
  return s;
}

// One rank with two blocks, x 1..3 and x 4..6 of a 6x4x4 domain, sends the cells of the DensField box
// (z 2..3) of each as one payload, as the adaptor would.
void stream_frames(const std::string& layout, const std::string& endpoint, int frames) {
  constexpr std::uint64_t kDigest = 0x5eedf00d;
  povstream::server::test::WireClient rank0(endpoint, 0, 0x1234abcd);
  rank0.hello(1, kDigest);
  rank0.config(prm_text(layout), {6, 4, 4}, kDigest);
  const auto left = povstream::server::test::box({1, 1, 2}, {3, 4, 3});
  const auto right = povstream::server::test::box({4, 1, 2}, {6, 4, 3});
  for (int f = 0; f < frames; ++f) {
    std::vector<double> a, b;
    for (int k = 2; k <= 3; ++k)
      for (int j = 1; j <= 4; ++j) {
        for (int i = 1; i <= 3; ++i) a.push_back(f + 0.1 * i + (j - 1) + (k - 1));
        for (int i = 4; i <= 6; ++i) b.push_back(f + 0.1 * i + (j - 1) + (k - 1));
      }
    rank0.densfield(f, 0, 0, left, a);
    rank0.densfield(f, 0, 1, right, b);
    rank0.end_of_frame(f, f, 2, kDigest);
  }
  rank0.bye(frames, frames, 0);
}

double expected_value(int f, int i, int j, int k) {
  return f + 0.1 * i + (j - 1) + (k - 1);
}

}  // namespace

TEST(Server, WritesSeamlessDf3sStitchedFromAllPatchesAndTheScene) {
  TempDir dir;
  const fs::path out = dir.path() / "out";
  RunningServer server(out.string());
  stream_frames("seamless", server.endpoint(), 3);
  ASSERT_TRUE(server.join_within(minutes(2))) << "the server did not exit after the run";
  EXPECT_EQ(server.rc(), 0);
  ASSERT_EQ(server.counters().frames_written, 3u);

  const povstream::scene::Quantizer q(0, 10, 2);
  for (int f = 0; f < 3; ++f) {
    const auto df3 =
        povstream::scene::read_df3((out / ("dat/DensField0_" + std::to_string(f) + ".df3")).string());
    ASSERT_EQ(df3.dims, (std::array<int, 3>{6, 4, 2}));
    ASSERT_EQ(df3.precision, 2);
    for (int k = 2; k <= 3; ++k)
      for (int j = 1; j <= 4; ++j)
        for (int i = 1; i <= 6; ++i) {
          const double v = expected_value(f, i, j, k);
          std::uint8_t code[2];
          q.run(&v, povstream::scene::ValueType::Float64, 1, code);
          EXPECT_EQ(df3.at(i - 1, j - 1, k - 2), std::uint32_t(code[0] << 8 | code[1]))
              << i << "," << j << "," << k;
        }
  }
  EXPECT_TRUE(fs::exists(out / "Globals.inc"));
  EXPECT_TRUE(fs::exists(out / "Cam0.pov"));
  EXPECT_TRUE(fs::exists(out / "dat/DensField0.inc"));
  const auto manifest = povstream::server::Manifest::read(out.string());
  ASSERT_EQ(manifest.size(), 3u);
  EXPECT_EQ(manifest[2].frame, 2u);
  EXPECT_EQ(manifest[2].step, 2);
  // Nothing half-written is left behind.
  for (const auto& e : fs::recursive_directory_iterator(out))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

TEST(Server, PatchesLayoutWritesOneDf3PerPatchAsTheReport) {
  TempDir dir;
  const fs::path out = dir.path() / "out";
  RunningServer server(out.string());
  stream_frames("patches", server.endpoint(), 1);
  ASSERT_TRUE(server.join_within(minutes(2))) << "the server did not exit after the run";
  EXPECT_EQ(server.rc(), 0);
  ASSERT_EQ(server.counters().frames_written, 1u);
  const auto p0 = povstream::scene::read_df3((out / "dat/0/DensField0Patch0_0.df3").string());
  const auto p1 = povstream::scene::read_df3((out / "dat/0/DensField0Patch1_0.df3").string());
  EXPECT_EQ(p0.dims, (std::array<int, 3>{3, 4, 2}));
  EXPECT_EQ(p1.dims, (std::array<int, 3>{3, 4, 2}));
  EXPECT_TRUE(fs::exists(out / "dat/DensField0_0.inc"));  // the frame's patches
}

TEST(Server, SurvivesHostileMessagesAndKeepsServing) {
  TempDir dir;
  const fs::path out = dir.path() / "out";
  RunningServer server(out.string());
  {
    zmq::context_t ctx;
    zmq::socket_t push(ctx, zmq::socket_type::dealer);
    push.set(zmq::sockopt::linger, 2000);
    push.connect(server.endpoint());
    push.send(zmq::str_buffer("not a protobuf at all \xff\xff\xff"), zmq::send_flags::none);
    povstream::wire::Header h;
    h.set_version(povstream::wire::VERSION_CURRENT);
    h.set_run_id(42);
    h.mutable_payload()->set_frame(0);  // a payload before any hello
    push.send(zmq::buffer(h.SerializeAsString()), zmq::send_flags::none);
    h.Clear();
    h.set_version(static_cast<povstream::wire::Version>(99));
    h.mutable_hello()->set_size(1);
    push.send(zmq::buffer(h.SerializeAsString()), zmq::send_flags::none);
    push.send(zmq::message_t(), zmq::send_flags::none);  // empty
  }
  ASSERT_TRUE(eventually([&] { return server.counters().rejected >= 4; }));
  EXPECT_EQ(server.counters().rejected, 4u);
  // A real run after the garbage is served normally.
  stream_frames("seamless", server.endpoint(), 2);
  ASSERT_TRUE(server.join_within(minutes(2))) << "the server did not exit after the run";
  EXPECT_EQ(server.rc(), 0);
  EXPECT_EQ(server.counters().frames_written, 2u);
}

// Every rejection is counted; the first 10 are logged in full, the 10th says that the rest are suppressed,
// and every 100th says how many so far. Ranks print as sent (unsigned), run ids in 16 hex digits.
TEST(Server, RejectionsBeyondTheTenthAreCountedAndSaidToBeSuppressed) {
  TempDir dir;
  CapturedLog log;
  {
    RunningServer server((dir.path() / "out").string(), false);
    zmq::context_t ctx;
    zmq::socket_t push(ctx, zmq::socket_type::dealer);
    push.set(zmq::sockopt::linger, 2000);
    push.connect(server.endpoint());
    povstream::wire::Header h;
    h.set_version(povstream::wire::VERSION_CURRENT);
    h.set_run_id(0x99);
    h.set_rank(4000000000u);
    h.mutable_payload()->set_frame(0);  // before any hello
    for (int i = 0; i < 205; ++i) push.send(zmq::buffer(h.SerializeAsString()), zmq::send_flags::none);
    ASSERT_TRUE(eventually([&] { return server.counters().rejected >= 205; }));
    server.stop();
    EXPECT_EQ(server.rc(), 0);
    EXPECT_EQ(server.counters().rejected, 205u);
  }
  const std::string text = log.text();
  EXPECT_NE(
      text.find("rejected message #1: message from rank 4000000000 of run 0000000000000099 that has not "
                "said hello"),
      std::string::npos)
      << text;
  EXPECT_EQ(text.find("-294967296"), std::string::npos) << text;
  EXPECT_NE(text.find("rejected message #10: message from rank 4000000000 of run 0000000000000099 that has "
                      "not said hello (further rejections suppressed, logged every 100th)"),
            std::string::npos)
      << text;
  EXPECT_EQ(text.find("rejected message #11:"), std::string::npos) << text;
  EXPECT_NE(text.find("further rejections suppressed, 100 so far"), std::string::npos) << text;
  EXPECT_NE(text.find("further rejections suppressed, 200 so far"), std::string::npos) << text;
  EXPECT_NE(text.find(", 205 rejected,"), std::string::npos) << "the summary gives the total: " << text;
}

// A hello that claims a rank beyond what MPI can number is refused and printed as sent.
TEST(Server, HelloFromRankBeyondIntIsRefusedAndPrintedUnsigned) {
  TempDir dir;
  CapturedLog log;
  {
    RunningServer server((dir.path() / "out").string(), false);
    zmq::context_t ctx;
    zmq::socket_t push(ctx, zmq::socket_type::dealer);
    push.set(zmq::sockopt::linger, 2000);
    push.connect(server.endpoint());
    povstream::wire::Header h;
    h.set_version(povstream::wire::VERSION_CURRENT);
    h.set_run_id(153);
    h.set_rank(4000000000u);
    h.mutable_hello()->set_size(4000000001u);
    push.send(zmq::buffer(h.SerializeAsString()), zmq::send_flags::none);
    ASSERT_TRUE(eventually([&] { return server.counters().rejected >= 1; }));
    server.stop();
  }
  const std::string text = log.text();
  EXPECT_NE(text.find("hello from rank 4000000000 of a run of 4000000001 ranks, more than MPI can have"),
            std::string::npos)
      << text;
}
