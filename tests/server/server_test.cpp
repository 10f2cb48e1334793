// The server in a thread, fed by hand-made ranks speaking wire v2 (wire_client.hpp) and by hostile raw
// ZeroMQ peers.
#include "povstream/server/server.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <thread>
#include <zmq.hpp>

#include "povstream.pb.h"
#include "povstream/scene/df3.hpp"
#include "povstream/server/manifest.hpp"
#include "wire_client.hpp"

namespace fs = std::filesystem;
using namespace std::chrono;

namespace {

struct TempDir {
  fs::path path =
      fs::temp_directory_path() / ("povstream-server-" + std::to_string(getpid()) + "-" +
                                   std::to_string(steady_clock::now().time_since_epoch().count()));
  TempDir() { fs::create_directories(path); }
  ~TempDir() { fs::remove_all(path); }
};

class RunningServer {
 public:
  explicit RunningServer(const std::string& out, bool exit_after_run = true) {
    povstream::server::ServeOptions o;
    o.listen = "tcp://127.0.0.1:*";
    o.out = out;
    o.exit_after_run = exit_after_run;
    server_ = std::make_unique<povstream::server::Server>(o);
    endpoint_ = server_->bound_endpoint();
    thread_ = std::thread([this] { rc_ = server_->run(stop_); });
  }
  ~RunningServer() { stop(); }
  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  // Waits for the server to exit by itself (exit_after_run).
  bool join_within(milliseconds limit) {
    const auto end = steady_clock::now() + limit;
    while (steady_clock::now() < end) {
      if (server_->counters().frames_written + server_->counters().frames_discarded >= want_) break;
      std::this_thread::sleep_for(milliseconds(20));
    }
    stop();
    return true;
  }
  void expect_frames(std::uint64_t n) { want_ = n; }
  const std::string& endpoint() const { return endpoint_; }
  povstream::server::ServeCounters counters() const { return server_->counters(); }

 private:
  std::unique_ptr<povstream::server::Server> server_;
  std::string endpoint_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  std::uint64_t want_ = 0;
  int rc_ = -1;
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
  const fs::path out = dir.path / "out";
  RunningServer server(out.string());
  server.expect_frames(3);
  stream_frames("seamless", server.endpoint(), 3);
  server.join_within(seconds(20));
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
  const fs::path out = dir.path / "out";
  RunningServer server(out.string());
  server.expect_frames(1);
  stream_frames("patches", server.endpoint(), 1);
  server.join_within(seconds(20));
  ASSERT_EQ(server.counters().frames_written, 1u);
  const auto p0 = povstream::scene::read_df3((out / "dat/0/DensField0Patch0_0.df3").string());
  const auto p1 = povstream::scene::read_df3((out / "dat/0/DensField0Patch1_0.df3").string());
  EXPECT_EQ(p0.dims, (std::array<int, 3>{3, 4, 2}));
  EXPECT_EQ(p1.dims, (std::array<int, 3>{3, 4, 2}));
  EXPECT_TRUE(fs::exists(out / "dat/DensField0_0.inc"));  // the frame's patches
}

TEST(Server, SurvivesHostileMessagesAndKeepsServing) {
  TempDir dir;
  const fs::path out = dir.path / "out";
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
  for (int i = 0; i < 100 && server.counters().rejected < 4; ++i)
    std::this_thread::sleep_for(milliseconds(20));
  EXPECT_EQ(server.counters().rejected, 4u);
  // A real run after the garbage is served normally.
  server.expect_frames(2);
  stream_frames("seamless", server.endpoint(), 2);
  server.join_within(seconds(20));
  EXPECT_EQ(server.counters().frames_written, 2u);
}
