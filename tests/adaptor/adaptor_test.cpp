// The adaptor against a real ZeroMQ peer (or none, or a TCP service that is not povstream), without MPI:
// SerialComm.
#include "povstream/adaptor.hpp"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <regex>
#include <set>
#include <thread>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "povstream.pb.h"
#include "povstream/wire/cell_mask.hpp"
#include "povstream/wire/object_record.hpp"

namespace fs = std::filesystem;
namespace rec = povstream::wire::object_record;
using namespace std::chrono;

namespace {

class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() /
            ("povstream-adaptor-" + std::to_string(getpid()) + "-" + std::to_string(counter_++));
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string file(const std::string& name, const std::string& content) const {
    std::ofstream(path_ / name) << content;
    return (path_ / name).string();
  }

 private:
  static inline int counter_ = 0;
  fs::path path_;
};

// A port nobody listens on: bound by the OS, then released.
std::string unused_endpoint() {
  zmq::context_t ctx;
  zmq::socket_t s(ctx, zmq::socket_type::pull);
  s.bind("tcp://127.0.0.1:*");
  std::string ep = s.get(zmq::sockopt::last_endpoint);
  s.close();
  return ep;
}

const char* kPrm = R"(
lbm { domain <8,6,4>; }
povray {
  spacing 5;
  queue_mb %QUEUE%;
  queue %POLICY%;
  block_timeout 0.2;
  close_timeout 5;
  DensField { x L 3..6; y L 0..'domainY'; z L 2..2; field FIELD_VELOCITY; range 0..1; precision 1; }
  DensField { x L 0..'domainX'; y L 0..'domainY'; z L 0..'domainZ'; field FIELD_DENS; range 0.9..1.1; precision 2; }
  camera { position L <4,3,20>; lookAt L <4,3,2>; }
  resource { file "textures.inc"; }
  resource { file extra.inc; }
}
)";

std::string prm(double queue_mb, const std::string& policy) {
  std::string s = kPrm;
  s.replace(s.find("%QUEUE%"), 7, std::to_string(queue_mb));
  s.replace(s.find("%POLICY%"), 8, policy);
  return s;
}

std::unique_ptr<povstream::Adaptor> open_adaptor(const TempDir& dir, const std::string& endpoint,
                                                 double queue_mb = 64, const std::string& policy = "drop") {
  dir.file("extra.inc", "#declare Extra = 1;\n");
  povstream::AdaptorOptions o;
  o.parameter_file = dir.file("run.prm", prm(queue_mb, policy));
  o.domain = {8, 6, 4};
  o.endpoint = endpoint;
  return povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>());
}

// A whole-domain velocity field, one ghost layer, SoA (x fastest, then component planes).
struct Velocity {
  static constexpr int g = 1, nx = 8 + 2, ny = 6 + 2, nz = 4 + 2;
  std::vector<double> v = std::vector<double>(3 * nx * ny * nz);
  double& at(int c, int i, int j, int k) {
    return v[((c * nz + (k + g - 1)) * ny + (j + g - 1)) * nx + (i + g - 1)];
  }
  povstream_patch patch() {
    const int lo[3] = {1, 1, 1}, hi[3] = {8, 6, 4};
    povstream_patch p;
    povstream_patch_contiguous(&p, lo, hi, g, v.data(), POVSTREAM_FLOAT64, 3, 0);
    return p;
  }
};

povstream::wire::Header header_of(const std::string& m) {
  povstream::wire::Header h;
  EXPECT_TRUE(h.ParseFromString(m));
  return h;
}

// A povstream server of protocol 2 as far as the adaptor can tell, in a thread of the test: a ROUTER bound
// on loopback that records every message (without its routing id) and answers with Acks: after Hello,
// after Bye, and (ack_every_frame) after each EndOfFrame. WrongRun answers with another run's id, NoBye
// never answers Bye, Never never answers at all, ResendOnce asks for the run again (Ack.resend) in its
// first Ack after an EndOfFrame. `bind` may name the endpoint of a server this one replaces; every Ack
// carries `instance`.
class TestServer {
 public:
  // Restarted: as a real server that was restarted, it knows a rank only from a Hello it heard and answers
  // anything else with Ack.resend.
  enum class Answer { Povstream, WrongRun, NoBye, Never, ResendOnce, Restarted };
  explicit TestServer(Answer answer = Answer::Povstream, bool ack_every_frame = false,
                      const std::string& bind = "tcp://127.0.0.1:*", std::uint64_t instance = 1)
      : answer_(answer),
        every_frame_(ack_every_frame),
        instance_(instance),
        router_(ctx_, zmq::socket_type::router) {
    router_.set(zmq::sockopt::linger, 0);
    router_.bind(bind);
    endpoint_ = router_.get(zmq::sockopt::last_endpoint);
    thread_ = std::thread([this] { loop(); });
  }
  ~TestServer() {
    stop_ = true;
    thread_.join();
  }
  const std::string& endpoint() const { return endpoint_; }
  // Every message so far, each as its parts (header first).
  std::vector<std::vector<std::string>> messages() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return messages_;
  }

 private:
  void loop() {
    std::uint64_t end_of_frames = 0, last_frame = 0;
    while (!stop_) {
      zmq::pollitem_t item{router_.handle(), 0, ZMQ_POLLIN, 0};
      zmq::poll(&item, 1, std::chrono::milliseconds(60));
      std::vector<zmq::message_t> parts;
      if (!zmq::recv_multipart(router_, std::back_inserter(parts), zmq::recv_flags::dontwait)) continue;
      std::vector<std::string> m;
      for (std::size_t i = 1; i < parts.size(); ++i) m.push_back(parts[i].to_string());
      povstream::wire::Header h;
      if (m.empty() || !h.ParseFromString(m[0])) continue;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        messages_.push_back(m);
      }
      // As the server counts: frames that arrived whole, never a dropped one.
      if (h.has_end_of_frame() && !h.end_of_frame().dropped())
        ++end_of_frames, last_frame = h.end_of_frame().frame();
      if (answer_ == Answer::Never || (answer_ == Answer::NoBye && h.has_bye())) continue;
      if (answer_ == Answer::Restarted && h.has_hello()) heard_.insert(parts[0].to_string());
      if (answer_ == Answer::Restarted && !heard_.count(parts[0].to_string())) {
        povstream::wire::Header ack;
        ack.set_version(povstream::wire::VERSION_CURRENT);
        ack.set_run_id(h.run_id());
        ack.set_rank(h.rank());
        ack.mutable_ack()->set_resend(true);
        ack.mutable_ack()->set_instance(instance_);
        router_.send(zmq::buffer(parts[0].to_string()), zmq::send_flags::sndmore);
        router_.send(zmq::buffer(ack.SerializeAsString()));
        continue;
      }
      if (h.has_hello() || h.has_bye() || (h.has_end_of_frame() && every_frame_)) {
        povstream::wire::Header ack;
        ack.set_version(povstream::wire::VERSION_CURRENT);
        ack.set_run_id(answer_ == Answer::WrongRun ? h.run_id() + 1 : h.run_id());
        ack.set_rank(h.rank());
        auto* a = ack.mutable_ack();
        a->set_frames_received(end_of_frames);
        a->set_last_frame(last_frame);
        a->set_bye(h.has_bye());
        a->set_server("adaptor_test server (protocol 2)");
        a->set_instance(instance_);
        if (answer_ == Answer::ResendOnce && h.has_end_of_frame() && !resent_) {
          resent_ = true;
          a->set_resend(true);
        }
        router_.send(zmq::buffer(parts[0].to_string()), zmq::send_flags::sndmore);
        router_.send(zmq::buffer(ack.SerializeAsString()));
      }
    }
  }

  Answer answer_;
  bool every_frame_;
  std::uint64_t instance_;
  bool resent_ = false;
  std::set<std::string> heard_;  // Restarted: the connections that said Hello
  zmq::context_t ctx_{1};
  zmq::socket_t router_;
  std::string endpoint_;
  std::atomic<bool> stop_{false};
  mutable std::mutex mutex_;
  std::vector<std::vector<std::string>> messages_;
  std::thread thread_;
};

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

// The lines of `text` that contain `what`.
std::vector<std::string> lines_with(const std::string& text, const std::string& what) {
  std::vector<std::string> out;
  std::size_t b = 0;
  while (b < text.size()) {
    std::size_t e = text.find('\n', b);
    if (e == std::string::npos) e = text.size();
    const std::string line = text.substr(b, e - b);
    if (line.find(what) != std::string::npos) out.push_back(line);
    b = e + 1;
  }
  return out;
}

Velocity moving_velocity() {
  Velocity u;
  for (int k = 1; k <= 4; ++k)
    for (int j = 1; j <= 6; ++j)
      for (int i = 1; i <= 8; ++i) {
        u.at(0, i, j, k) = 0.1 * i;
        u.at(1, i, j, k) = 0.01 * j;
        u.at(2, i, j, k) = 0.001 * k;
      }
  return u;
}

}  // namespace

TEST(Adaptor, StreamsHelloConfigPayloadsAndEndOfFrameToARealServer) {
  TestServer server;
  TempDir dir;
  const auto opened = steady_clock::now();
  auto a = open_adaptor(dir, server.endpoint());
  EXPECT_TRUE(a->needs_field("FIELD_VELOCITY"));
  EXPECT_FALSE(a->needs_field("FIELD_PRESSURE"));

  Velocity u = moving_velocity();
  // Steps 0..9 with spacing 5: frames 0 (step 0) and 1 (step 5), numbered from 0 whatever the spacing.
  int frames = 0;
  for (int step = 0; step < 10; ++step) {
    if (!a->begin_frame(step)) continue;
    a->put_field("FIELD_VELOCITY", u.patch());
    povstream::FrameStats st;
    EXPECT_EQ(a->end_frame(&st), povstream::FrameStatus::Ok);
    EXPECT_EQ(st.frame, static_cast<std::uint64_t>(frames));
    ++frames;
  }
  EXPECT_EQ(frames, 2);
  // The time spent in the adaptor's calls is counted, and is part of the time since open.
  const auto st = a->stats();
  EXPECT_GT(st.seconds, 0.0);
  EXPECT_LT(st.seconds, duration<double>(steady_clock::now() - opened).count());
  testing::internal::CaptureStderr();
  a->close();
  const std::string log = testing::internal::GetCapturedStderr();
  // close waited for the server's answer to Bye: everything is there, and both frames are delivered.
  EXPECT_EQ(a->stats().frames_delivered, 2u);
  EXPECT_EQ(
      lines_with(log,
                 "closed: 2 frames produced, 2 sent, 2 delivered (acknowledged by the server), 0 dropped;")
          .size(),
      1u)
      << log;
  EXPECT_TRUE(lines_with(log, "warning").empty()) << log;

  const auto msgs = server.messages();
  ASSERT_EQ(msgs.size(), 2u + 2 * 2 + 1) << "Hello, Config, 2 x (Payload, EndOfFrame), Bye";
  auto hello = header_of(msgs[0][0]);
  ASSERT_TRUE(hello.has_hello());
  EXPECT_EQ(hello.version(), povstream::wire::VERSION_CURRENT);
  EXPECT_EQ(hello.hello().size(), 1u);
  auto config = header_of(msgs[1][0]);
  ASSERT_TRUE(config.has_config());
  EXPECT_EQ(config.run_id(), hello.run_id());
  const std::uint64_t digest = config.config().config_digest();
  EXPECT_NE(digest, 0u);
  EXPECT_EQ(hello.hello().config_digest(), digest) << "the server rejects a rank whose digest differs";
  EXPECT_NE(config.config().parameter_text().find("FIELD_VELOCITY"), std::string::npos);
  ASSERT_EQ(config.config().resources_size(), 1);
  EXPECT_EQ(config.config().resources(0).index(), 0u);
  EXPECT_EQ(config.config().resources(0).content(), "#declare Extra = 1;\n");
  for (int f = 0; f < 2; ++f) {
    const auto& parts = msgs[2 + 2 * f];
    auto h = header_of(parts[0]);
    ASSERT_TRUE(h.has_payload());
    const auto& p = h.payload();
    EXPECT_EQ(p.frame(), static_cast<std::uint64_t>(f));
    EXPECT_EQ(p.kind(), povstream::wire::PAYLOAD_KIND_DENSFIELD);
    EXPECT_EQ(p.item(), 0u);
    EXPECT_EQ(p.patch(), 0u);
    EXPECT_EQ(p.encoding(), povstream::wire::ENCODING_RAW);
    EXPECT_EQ(p.type(), povstream::wire::VALUE_TYPE_FLOAT64);
    EXPECT_EQ(p.components(), 1u) << "a vector field travels as its norm";
    // Only the DensField box travels: cells 3..6 x 1..6 x 2..2, as the norm of the velocity.
    ASSERT_TRUE(p.has_box());
    const auto& b = p.box();
    EXPECT_EQ(std::vector<int>({b.xlo(), b.ylo(), b.zlo(), b.xhi(), b.yhi(), b.zhi()}),
              std::vector<int>({3, 1, 2, 6, 6, 2}));
    ASSERT_EQ(parts.size(), 2u);
    ASSERT_EQ(parts[1].size(), 4u * 6u * 1u * sizeof(double));
    const double* v = reinterpret_cast<const double*>(parts[1].data());
    for (int j = 1; j <= 6; ++j)
      for (int i = 3; i <= 6; ++i) {
        const double want = std::sqrt(0.01 * i * i + 1e-4 * j * j + 1e-6 * 4);
        EXPECT_DOUBLE_EQ(v[(j - 1) * 4 + (i - 3)], want);
      }
    auto e = header_of(msgs[3 + 2 * f][0]);
    ASSERT_TRUE(e.has_end_of_frame());
    EXPECT_EQ(e.end_of_frame().frame(), static_cast<std::uint64_t>(f));
    EXPECT_EQ(e.end_of_frame().step(), 5 * f);
    EXPECT_EQ(e.end_of_frame().messages(), 1u);
    EXPECT_FALSE(e.end_of_frame().dropped());
    EXPECT_EQ(e.end_of_frame().config_digest(), digest);
  }
  auto bye = header_of(msgs[6][0]);
  ASSERT_TRUE(bye.has_bye());
  EXPECT_EQ(bye.bye().frames_sent(), 2u);
}

// EndOfFrame counts every Payload message of the frame, whatever the DensField; patch numbers count the
// blocks of each DensField.
TEST(Adaptor, EndOfFrameCountsEveryPayloadOfTheFrame) {
  TestServer server;
  TempDir dir;
  auto a = open_adaptor(dir, server.endpoint());
  // Two blocks per field, split in z: velocity's box (z 2..2) meets the lower one only, density's both.
  std::vector<double> rho(Velocity::nx * Velocity::ny * 4, 1.0);
  std::vector<double> vel(3 * Velocity::nx * Velocity::ny * 4, 0.5);
  ASSERT_TRUE(a->begin_frame(0));
  for (int half = 0; half < 2; ++half) {
    const int lo[3] = {1, 1, 1 + 2 * half}, hi[3] = {8, 6, 2 + 2 * half};
    povstream_patch pv, pr;
    povstream_patch_contiguous(&pv, lo, hi, 1, vel.data(), POVSTREAM_FLOAT64, 3, 1);
    povstream_patch_contiguous(&pr, lo, hi, 1, rho.data(), POVSTREAM_FLOAT64, 1, 1);
    a->put_field("FIELD_VELOCITY", pv);
    a->put_field("FIELD_DENS", pr);
  }
  ASSERT_EQ(a->end_frame(), povstream::FrameStatus::Ok);
  a->close();
  std::vector<std::pair<std::uint32_t, std::uint32_t>> payloads;  // (item, patch)
  std::uint32_t counted = 0;
  for (const auto& m : server.messages()) {
    const auto h = header_of(m[0]);
    if (h.has_payload()) payloads.emplace_back(h.payload().item(), h.payload().patch());
    if (h.has_end_of_frame()) counted = h.end_of_frame().messages();
  }
  EXPECT_EQ(payloads, (std::vector<std::pair<std::uint32_t, std::uint32_t>>{{0, 0}, {1, 0}, {1, 1}}));
  EXPECT_EQ(counted, 3u);
}

// With `interpolation`, each block ships its part of the box grown by the layers the interpolation reads
// (clipped to the domain), also a block that holds only such layers; without it, nothing more.
TEST(Adaptor, InterpolatedDensFieldsShipTheLayersAroundTheirBox) {
  TestServer server;
  TempDir dir;
  povstream::AdaptorOptions o;
  o.parameter_file = dir.file("interp.prm", R"(
povray {
  close_timeout 5;
  DensField { x L 3..4; y L 2..5; z L 2..2; field FIELD_VELOCITY; range 0..1; precision 4; interpolation 1; }
  DensField { x L 1..4; y L 0..'domainY'; z L 3..4; field FIELD_VELOCITY; range 0..1; precision 4; interpolation 2; }
  DensField { x L 3..4; y L 2..5; z L 2..2; field FIELD_VELOCITY; range 0..1; precision 4; }
  camera { position L <4,3,20>; lookAt L <4,3,2>; }
}
)");
  o.domain = {8, 6, 4};
  o.endpoint = server.endpoint();
  auto a = povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>());
  Velocity whole = moving_velocity();
  // Two blocks, split in x at 4|5: the second one holds only DensField 0's and 1's layers.
  std::vector<std::vector<double>> halves(2);
  ASSERT_TRUE(a->begin_frame(0));
  for (int h = 0; h < 2; ++h) {
    constexpr int nx = 4 + 2, ny = 6 + 2, nz = 4 + 2;
    halves[h].assign(3 * nx * ny * nz, 0.0);
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k <= 5; ++k)
        for (int j = 0; j <= 7; ++j)
          for (int i = 0; i <= 5; ++i)
            halves[h][((c * nz + k) * ny + j) * nx + i] =
                whole.v[((c * Velocity::nz + k) * Velocity::ny + j) * Velocity::nx + (i + 4 * h)];
    const int lo[3] = {1 + 4 * h, 1, 1}, hi[3] = {4 + 4 * h, 6, 4};
    povstream_patch p;
    povstream_patch_contiguous(&p, lo, hi, 1, halves[h].data(), POVSTREAM_FLOAT64, 3, 0);
    a->put_field("FIELD_VELOCITY", p);
  }
  ASSERT_EQ(a->end_frame(), povstream::FrameStatus::Ok);
  a->close();
  struct Got {
    std::uint32_t item, patch;
    std::vector<int> box;
  };
  std::vector<Got> got;
  for (const auto& m : server.messages()) {
    const auto h = header_of(m[0]);
    if (!h.has_payload()) continue;
    const auto& b = h.payload().box();
    got.push_back(
        {h.payload().item(), h.payload().patch(), {b.xlo(), b.ylo(), b.zlo(), b.xhi(), b.yhi(), b.zhi()}});
    // The values are the solver's, cell by cell (the norm of the velocity).
    ASSERT_EQ(m[1].size(), std::size_t(b.xhi() - b.xlo() + 1) * (b.yhi() - b.ylo() + 1) *
                               (b.zhi() - b.zlo() + 1) * sizeof(double));
    const double* v = reinterpret_cast<const double*>(m[1].data());
    for (int k = b.zlo(); k <= b.zhi(); ++k)
      for (int j = b.ylo(); j <= b.yhi(); ++j)
        for (int i = b.xlo(); i <= b.xhi(); ++i)
          EXPECT_DOUBLE_EQ(*v++, std::sqrt(0.01 * i * i + 1e-4 * j * j + 1e-6 * k * k))
              << i << "," << j << "," << k;
  }
  ASSERT_EQ(got.size(), 5u);
  // DensField 0: cells 3..4 x 2..5 x 2..2 and one layer: x 2..5, y 1..6, z 1..3.
  EXPECT_EQ(got[0].item, 0u);
  EXPECT_EQ(got[0].box, (std::vector<int>{2, 1, 1, 4, 6, 3}));
  // DensField 1: cells 1..4 x 1..6 x 3..4 and two layers, clipped to the domain: x 1..6, y 1..6, z 1..4.
  EXPECT_EQ(got[1].item, 1u);
  EXPECT_EQ(got[1].box, (std::vector<int>{1, 1, 1, 4, 6, 4}));
  // DensField 2, no interpolation: its box only, and from the first block only.
  EXPECT_EQ(got[2].item, 2u);
  EXPECT_EQ(got[2].box, (std::vector<int>{3, 2, 2, 4, 5, 2}));
  // The second block: only layers of DensFields 0 and 1.
  EXPECT_EQ(got[3].item, 0u);
  EXPECT_EQ(got[3].patch, 1u);
  EXPECT_EQ(got[3].box, (std::vector<int>{5, 1, 1, 5, 6, 3}));
  EXPECT_EQ(got[4].item, 1u);
  EXPECT_EQ(got[4].box, (std::vector<int>{5, 1, 1, 6, 6, 4}));
}

// Delivered frames are the ones the server counted that were not dropped; the counts follow the server's
// Acks during the run, read by the courier.
TEST(Adaptor, DeliveredCountsFollowTheServersAcksAndLeaveDroppedFramesOut) {
  TestServer server(TestServer::Answer::Povstream, /*ack_every_frame=*/true);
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
    "a connection was accepted, but not by a ZeroMQ ROUTER that lets this rank in: another kind of socket, or "
    "a server that requires CURVE (serve --key), which wants server_key and client_key here";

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
  EXPECT_EQ(
      lines_with(log,
                 "warning: the server at " + endpoint +
                     " never answered: 1 frames produced, 1 sent, 0 delivered, 0 dropped (" + kNotARouter +
                     "; is a povstream server listening there?)")
          .size(),
      1u)
      << log;
}

// A ZeroMQ ROUTER that reads everything and never answers: still nothing is delivered.
TEST(Adaptor, CloseWarnsThatNothingWasDeliveredToARouterThatNeverAnswers) {
  TestServer server(TestServer::Answer::Never);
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
  TestServer server(TestServer::Answer::NoBye, /*ack_every_frame=*/true);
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
  TestServer server(TestServer::Answer::WrongRun);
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

TEST(Adaptor, WithoutServerDropsWithinItsQueueAndCloseReturns) {
  TempDir dir;
  // 64^3 doubles would not fit: use the small domain, with a queue of a few frames.
  const double queue_mb = 2000.0 * 8 / (1 << 20);  // about 2000 doubles
  auto a = open_adaptor(dir, unused_endpoint(), queue_mb);
  Velocity u;
  std::vector<double> rho(Velocity::nx * Velocity::ny * Velocity::nz, 1.0);
  povstream_patch pr;
  const int lo[3] = {1, 1, 1}, hi[3] = {8, 6, 4};
  povstream_patch_contiguous(&pr, lo, hi, 1, rho.data(), POVSTREAM_FLOAT64, 1, 1);
  std::uint64_t ok = 0, dropped = 0;
  for (int step = 0; step < 5000; step += 5) {
    ASSERT_TRUE(a->begin_frame(step));
    a->put_field("FIELD_VELOCITY", u.patch());
    a->put_field("FIELD_DENS", pr);
    (a->end_frame() == povstream::FrameStatus::Ok ? ok : dropped)++;
    // Bulk data stays within the queue; the end-of-frame notices (under 128 bytes each) are sent even for
    // dropped frames so a server never waits for them, and sit on top.
    const auto st = a->stats();
    ASSERT_LE(st.bytes_in_flight,
              static_cast<std::uint64_t>(queue_mb * (1 << 20)) + 128 * st.frames_produced);
  }
  const auto st = a->stats();
  EXPECT_EQ(st.frames_produced, 1000u);
  EXPECT_EQ(st.frames_sent + st.frames_dropped, st.frames_produced);
  EXPECT_EQ(st.frames_delivered, 0u) << "nobody acknowledged anything";
  EXPECT_EQ(st.frames_dropped, dropped);
  EXPECT_GT(dropped, 900u) << "with nobody listening almost every frame must be dropped";
  EXPECT_GT(ok, 0u) << "the first frames fit into the queue";
  // close gives up after close_timeout (5 s): a minute means it hung, on any machine however loaded.
  const auto t0 = steady_clock::now();
  a->close();
  EXPECT_LT(steady_clock::now() - t0, seconds(60)) << "close must not hang";
}

TEST(Adaptor, BlockPolicyWaitsAtMostItsTimeoutThenDrops) {
  TempDir dir;
  auto a = open_adaptor(dir, unused_endpoint(), 1000.0 * 8 / (1 << 20), "block");
  std::vector<double> rho(Velocity::nx * Velocity::ny * Velocity::nz, 1.0);
  povstream_patch pr;
  const int lo[3] = {1, 1, 1}, hi[3] = {8, 6, 4};
  povstream_patch_contiguous(&pr, lo, hi, 1, rho.data(), POVSTREAM_FLOAT64, 1, 1);
  // 192 doubles a frame against a queue of 1000: a few fit; then, with nobody draining, every frame waits
  // its block_timeout (0.2 s) and is dropped.
  int ok = 0, dropped = 0;
  for (int f = 0; f < 8; ++f) {
    a->begin_frame(f * 5);
    const auto t0 = steady_clock::now();
    a->put_field("FIELD_DENS", pr);
    const bool was_dropped = a->end_frame() == povstream::FrameStatus::Dropped;
    const auto waited = duration_cast<milliseconds>(steady_clock::now() - t0).count();
    if (was_dropped) {
      ++dropped;
      EXPECT_GE(waited, 190) << "a dropped frame in block mode must have waited for its timeout";
    } else {
      EXPECT_EQ(dropped, 0) << "a frame fitted after the queue was full, with nobody draining it";
      ++ok;
    }
  }
  EXPECT_GE(ok, 1);
  EXPECT_GE(dropped, 3);
  EXPECT_EQ(a->stats().frames_dropped, static_cast<std::uint64_t>(dropped));
  a->close();
}

TEST(Adaptor, RejectsBadCallsWithClearErrors) {
  TempDir dir;
  auto a = open_adaptor(dir, unused_endpoint());
  Velocity u;
  auto p = u.patch();
  EXPECT_THROW(a->put_field("FIELD_VELOCITY", p), povstream::AdaptorError);  // outside a frame
  ASSERT_TRUE(a->begin_frame(0));
  EXPECT_THROW(a->begin_frame(5), povstream::AdaptorError);  // frame still open
  p.hi[0] = 9;                                               // beyond the domain
  try {
    a->put_field("FIELD_VELOCITY", p);
    FAIL() << "accepted a block outside the domain";
  } catch (const povstream::AdaptorError& e) {
    EXPECT_NE(std::string(e.what()).find("not inside the domain"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("[povstream adaptor rank 0]"), std::string::npos) << e.what();
  }
  p = u.patch();
  p.components = 2;
  EXPECT_THROW(a->put_field("FIELD_VELOCITY", p), povstream::AdaptorError);
  a->end_frame();
}

TEST(Adaptor, OpenFailsWithThePlaceOfTheProblem) {
  TempDir dir;
  povstream::AdaptorOptions o;
  o.domain = {8, 6, 4};
  o.endpoint = unused_endpoint();
  o.parameter_file = (fs::temp_directory_path() / "povstream-does-not-exist.prm").string();
  EXPECT_THROW(povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>()),
               povstream::AdaptorError);

  // A user resource that is not there: named with its file, line and column.
  o.parameter_file = dir.file("missing.prm", "povray {\n  resource { file nowhere.inc; }\n}\n");
  try {
    povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>());
    FAIL();
  } catch (const povstream::AdaptorError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.prm:2:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("nowhere.inc"), std::string::npos) << e.what();
  }

  // No endpoint anywhere.
  unsetenv("POVSTREAM_ENDPOINT");
  o.endpoint.clear();
  o.parameter_file = dir.file("noserver.prm", "povray { spacing 1; }\n");
  try {
    povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>());
    FAIL();
  } catch (const povstream::AdaptorError& e) {
    EXPECT_NE(std::string(e.what()).find("POVSTREAM_ENDPOINT"), std::string::npos) << e.what();
  }
}

TEST(Adaptor, EndpointComesFromArgumentThenEnvironmentThenParameterFile) {
  TempDir dir;
  povstream::AdaptorOptions o;
  o.domain = {8, 6, 4};
  // The file writes the endpoint without "//" (waLBerla cuts lines there); the argument and the
  // environment may be written either way.
  o.parameter_file = dir.file("s.prm", "povray { server tcp:127.0.0.1:1; }\n");
  unsetenv("POVSTREAM_ENDPOINT");
  EXPECT_EQ(povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>())->endpoint(),
            "tcp://127.0.0.1:1");
  setenv("POVSTREAM_ENDPOINT", "tcp://127.0.0.1:2", 1);
  EXPECT_EQ(povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>())->endpoint(),
            "tcp://127.0.0.1:2");
  setenv("POVSTREAM_ENDPOINT", "tcp:127.0.0.1:4", 1);
  EXPECT_EQ(povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>())->endpoint(),
            "tcp://127.0.0.1:4");
  o.endpoint = "tcp://127.0.0.1:3";
  EXPECT_EQ(povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>())->endpoint(),
            "tcp://127.0.0.1:3");
  o.endpoint = "tcp:127.0.0.1:5";
  EXPECT_EQ(povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>())->endpoint(),
            "tcp://127.0.0.1:5");
  unsetenv("POVSTREAM_ENDPOINT");
}

TEST(Adaptor, AnEndpointThatIsNoneIsRefusedNamingWhereItCameFrom) {
  TempDir dir;
  povstream::AdaptorOptions o;
  o.domain = {8, 6, 4};
  o.parameter_file = dir.file("s.prm", "povray { server tcp:127.0.0.1:1; }\n");
  setenv("POVSTREAM_ENDPOINT", "127.0.0.1:2", 1);
  try {
    povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>());
    ADD_FAILURE() << "no error";
  } catch (const povstream::AdaptorError& e) {
    EXPECT_NE(
        std::string(e.what()).find("open: '127.0.0.1:2' is not a ZeroMQ endpoint ($POVSTREAM_ENDPOINT)"),
        std::string::npos)
        << e.what();
  }
  unsetenv("POVSTREAM_ENDPOINT");
  o.endpoint = "tcp:";
  try {
    povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>());
    ADD_FAILURE() << "no error";
  } catch (const povstream::AdaptorError& e) {
    EXPECT_NE(std::string(e.what()).find("(the endpoint passed to open)"), std::string::npos) << e.what();
  }
}

namespace {

// --- CellFields: flag patches become selection masks, sent whole only when they change -----------------

const char* kCellPrm = R"(
lbm { domain <8,6,4>; }
povray {
  close_timeout 5;
  CellField { x L 2..7; flag { value NOSLIP; } flag { value 768; wireframe; } flag { value 512; } }
  CellField { field OTHER; z L 3..4; flag { value 1; } }
}
)";

std::unique_ptr<povstream::Adaptor> open_cells(const TempDir& dir, const std::string& endpoint,
                                               const char* text = kCellPrm) {
  povstream::AdaptorOptions o;
  o.parameter_file = dir.file("cells.prm", text);
  o.domain = {8, 6, 4};
  o.endpoint = endpoint;
  return povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>());
}

// A whole-domain flag field of T with one ghost layer; `stride` elements between cells in x (an
// array of structures of `stride` members, the flags being the first).
template <class T>
struct Flags {
  static constexpr int g = 1, nx = 8 + 2, ny = 6 + 2, nz = 4 + 2;
  int stride = 1;
  std::vector<T> f;
  explicit Flags(int s = 1) : stride(s), f(std::size_t(s) * nx * ny * nz, T(0x7f)) {}  // ghosts: garbage
  T& at(int i, int j, int k) {
    return f[std::size_t(stride) * (((k + g - 1) * ny + (j + g - 1)) * nx + (i + g - 1))];
  }
  povstream_patch patch(povstream_value_type type) {
    const int lo[3] = {1, 1, 1}, hi[3] = {8, 6, 4};
    povstream_patch p;
    povstream_patch_contiguous(&p, lo, hi, g, f.data(), type, 1, 1);
    p.stride_x = stride;
    p.stride_y = std::int64_t(stride) * nx;
    p.stride_z = std::int64_t(stride) * nx * ny;
    return p;
  }
};

// Solid cells where (i + 2j + 3k) % 5 == 0, moving-wall bits on y = 6, fluid elsewhere.
template <class T>
Flags<T> channel_flags(int stride = 1) {
  Flags<T> fl(stride);
  for (int k = 1; k <= 4; ++k)
    for (int j = 1; j <= 6; ++j)
      for (int i = 1; i <= 8; ++i)
        fl.at(i, j, k) = T(((i + 2 * j + 3 * k) % 5 == 0 ? 256 : 1) | (j == 6 ? 512 : 0));
  return fl;
}

// The expected mask of a flag value over a box, x fastest.
template <class T>
std::vector<std::uint8_t> expected_mask(Flags<T>& fl, std::uint32_t value, const int lo[3], const int hi[3]) {
  std::vector<std::uint8_t> m;
  for (int k = lo[2]; k <= hi[2]; ++k)
    for (int j = lo[1]; j <= hi[1]; ++j)
      for (int i = lo[0]; i <= hi[0]; ++i) m.push_back((std::uint32_t(fl.at(i, j, k)) & value) == value);
  return m;
}

struct CellPayload {
  povstream::wire::Payload p;
  std::string bulk;
  std::vector<std::uint8_t> mask() const {
    const auto& b = p.box();
    const std::size_t n =
        std::size_t(b.xhi() - b.xlo() + 1) * (b.yhi() - b.ylo() + 1) * (b.zhi() - b.zlo() + 1);
    std::vector<std::uint8_t> m(n);
    povstream::wire::decode_cell_mask(p.encoding(), reinterpret_cast<const std::uint8_t*>(bulk.data()),
                                      bulk.size(), n, m.data());
    return m;
  }
};

std::vector<CellPayload> cell_payloads(const std::vector<std::vector<std::string>>& msgs) {
  std::vector<CellPayload> out;
  for (const auto& m : msgs) {
    const auto h = header_of(m[0]);
    if (!h.has_payload() || h.payload().kind() != povstream::wire::PAYLOAD_KIND_CELLFIELD) continue;
    EXPECT_EQ(m.size(), 2u) << "a CellField payload has one bulk part, empty when unchanged";
    out.push_back({h.payload(), m.size() > 1 ? m[1] : ""});
  }
  return out;
}

TEST(AdaptorCellField, MasksTravelOnceAndAgainWhenTheyChangeOrEveryFullMaskPeriod) {
  TestServer server;
  TempDir dir;
  auto a = open_cells(dir, server.endpoint());
  EXPECT_TRUE(a->needs_field("FLAG_FIELD"));
  EXPECT_TRUE(a->needs_field("OTHER"));
  auto fl = channel_flags<std::uint16_t>();
  const int frames = POVSTREAM_FULL_MASK_EVERY + 3;
  for (int step = 0; step < frames; ++step) {
    ASSERT_TRUE(a->begin_frame(step));
    if (step == 2) fl.at(4, 3, 2) = 256;  // one more solid cell (not on y = 6): only flag 0 changes
    a->put_flags("FLAG_FIELD", fl.patch(POVSTREAM_UINT16));
    a->end_frame();
  }
  a->close();
  EXPECT_EQ(a->stats().frames_delivered, std::uint64_t(frames));
  const auto cells = cell_payloads(server.messages());
  ASSERT_EQ(cells.size(), std::size_t(3 * frames))
      << "three flags of CellField 0 per frame, nothing of OTHER";
  const int lo[3] = {2, 1, 1}, hi[3] = {7, 6, 4};
  std::map<std::uint32_t, std::vector<std::uint64_t>> whole;  // flag -> frames it was sent whole
  std::map<std::uint32_t, std::uint64_t> digest;
  for (const auto& c : cells) {
    EXPECT_EQ(c.p.item(), 0u);
    EXPECT_EQ(c.p.patch(), 0u);
    EXPECT_EQ(c.p.type(), povstream::wire::VALUE_TYPE_UINT8);
    EXPECT_EQ(c.p.components(), 1u);
    EXPECT_EQ(c.p.box().xlo(), 2);
    EXPECT_EQ(c.p.box().xhi(), 7);
    EXPECT_EQ(c.p.box().zhi(), 4);
    EXPECT_TRUE(c.p.encoding() == povstream::wire::ENCODING_RUNS ||
                c.p.encoding() == povstream::wire::ENCODING_BITMASK);
    if (c.p.unchanged()) {
      EXPECT_TRUE(c.bulk.empty());
      EXPECT_EQ(c.p.digest(), digest[c.p.sub()]) << "frame " << c.p.frame();
      continue;
    }
    whole[c.p.sub()].push_back(c.p.frame());
    digest[c.p.sub()] = c.p.digest();
    EXPECT_EQ(c.p.digest(),
              povstream::wire::cell_mask_digest(
                  c.p.encoding(), reinterpret_cast<const std::uint8_t*>(c.bulk.data()), c.bulk.size()));
    // The mask of the flag field as it was in that frame.
    auto then = channel_flags<std::uint16_t>();
    if (c.p.frame() >= 2) then.at(4, 3, 2) = 256;
    const std::uint32_t value = c.p.sub() == 2 ? 512 : c.p.sub() == 1 ? 768 : 256;
    EXPECT_EQ(c.mask(), expected_mask(then, value, lo, hi))
        << "flag " << c.p.sub() << " frame " << c.p.frame();
  }
  const std::uint64_t period = POVSTREAM_FULL_MASK_EVERY;
  EXPECT_EQ(whole[0], (std::vector<std::uint64_t>{0, 2, 2 + period}));
  EXPECT_EQ(whole[1], (std::vector<std::uint64_t>{0, period}));
  EXPECT_EQ(whole[2], (std::vector<std::uint64_t>{0, period}));
  // What travelled: far less than the raw u16 flags of the box per frame.
  EXPECT_LT(a->stats().bytes_sent, std::uint64_t(frames) * 6 * 6 * 4 * 2 / 8);
}

TEST(AdaptorCellField, EveryTypeAndStrideGivesTheSameMasks) {
  std::vector<std::string> masks[3];
  int n = 0;
  for (auto type : {POVSTREAM_UINT8, POVSTREAM_UINT16, POVSTREAM_UINT32}) {
    TestServer server;
    TempDir dir;
    auto a = open_cells(dir, server.endpoint(), R"(
lbm { domain <8,6,4>; }
povray { close_timeout 5; CellField { flag { value 1; } flag { value 3; } } }
)");
    ASSERT_TRUE(a->begin_frame(0));
    // u8: the flags in an array of structures of 3 bytes; u16 and u32: contiguous.
    if (type == POVSTREAM_UINT8) {
      auto fl = channel_flags<std::uint8_t>(3);  // 256 and 512 do not fit: the low bits stay
      a->put_flags("FLAG_FIELD", fl.patch(type));
    } else if (type == POVSTREAM_UINT16) {
      auto fl = channel_flags<std::uint16_t>();
      a->put_flags("FLAG_FIELD", fl.patch(type));
    } else {
      auto fl = channel_flags<std::uint32_t>();
      a->put_flags("FLAG_FIELD", fl.patch(type));
    }
    a->end_frame();
    a->close();
    for (const auto& c : cell_payloads(server.messages())) {
      const auto m = c.mask();
      masks[n].push_back(std::string(m.begin(), m.end()));
    }
    ++n;
  }
  ASSERT_EQ(masks[0].size(), 2u);
  EXPECT_EQ(masks[0], masks[1]);
  EXPECT_EQ(masks[0], masks[2]);
  auto fl = channel_flags<std::uint32_t>();
  const int lo[3] = {1, 1, 1}, hi[3] = {8, 6, 4};
  const auto fluid = expected_mask(fl, 1, lo, hi), none = expected_mask(fl, 3, lo, hi);
  EXPECT_EQ(masks[0][0], std::string(fluid.begin(), fluid.end()));
  EXPECT_EQ(masks[0][1], std::string(none.begin(), none.end()));  // no cell has both bits 1 and 2
  EXPECT_EQ(std::count(masks[0][1].begin(), masks[0][1].end(), 1), 0);
}

TEST(AdaptorCellField, SeveralBlocksArePatchesOfTheirOwn) {
  TestServer server;
  TempDir dir;
  auto a = open_cells(dir, server.endpoint());
  auto fl = channel_flags<std::uint32_t>();
  for (int step = 0; step < 2; ++step) {
    ASSERT_TRUE(a->begin_frame(step));
    // Two blocks of the same allocation: x 1..4 and x 5..8 (the CellField covers x 2..7).
    auto left = fl.patch(POVSTREAM_UINT32), right = left;
    left.hi[0] = 4;
    right.lo[0] = 5;
    right.data = &fl.at(4, 0, 0);  // cell (lo - ghost) of the right block in every dimension
    a->put_flags("OTHER", left);   // CellField 1 (z 3..4), all of x
    a->put_flags("FLAG_FIELD", left);
    a->put_flags("FLAG_FIELD", right);
    a->end_frame();
  }
  a->close();
  const auto cells = cell_payloads(server.messages());
  ASSERT_EQ(cells.size(), 2u * (1 + 3 + 3));
  for (const auto& c : cells) {
    if (c.p.item() == 1) {
      EXPECT_EQ(c.p.patch(), 0u);
      EXPECT_EQ(c.p.box().zlo(), 3);
      EXPECT_EQ(c.p.box().xhi(), 4);
      continue;
    }
    const bool is_left = c.p.box().xhi() == 4;
    EXPECT_EQ(c.p.patch(), is_left ? 0u : 1u);
    EXPECT_EQ(c.p.box().xlo(), is_left ? 2 : 5);
    EXPECT_EQ(c.p.box().xhi(), is_left ? 4 : 7);
    EXPECT_EQ(c.p.unchanged(), c.p.frame() == 1);
    if (!c.p.unchanged()) {
      const int lo[3] = {c.p.box().xlo(), 1, 1}, hi[3] = {c.p.box().xhi(), 6, 4};
      EXPECT_EQ(c.mask(), expected_mask(fl, c.p.sub() == 2 ? 512 : c.p.sub() == 1 ? 768 : 256, lo, hi));
    }
  }
}

TEST(AdaptorCellField, RejectsBadFlagPatchesWithClearErrors) {
  TempDir dir;
  auto a = open_cells(dir, unused_endpoint());
  auto fl = channel_flags<std::uint16_t>();
  auto p = fl.patch(POVSTREAM_UINT16);
  auto message = [&](const povstream_patch& q) {
    try {
      a->put_flags("FLAG_FIELD", q);
    } catch (const povstream::AdaptorError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message(p).find("put_flags('FLAG_FIELD') outside a frame"), std::string::npos) << message(p);
  ASSERT_TRUE(a->begin_frame(0));
  auto q = p;
  q.type = POVSTREAM_FLOAT64;
  EXPECT_NE(message(q).find("a flag field has POVSTREAM_UINT8, UINT16 or UINT32 values"), std::string::npos);
  q = p;
  q.components = 3;
  EXPECT_NE(message(q).find("a flag field has 1 component, got 3"), std::string::npos);
  q = p;
  q.type = static_cast<povstream_value_type>(9);
  EXPECT_NE(message(q).find("unknown value type 9"), std::string::npos);
  q = p;
  q.hi[2] = 5;
  EXPECT_NE(message(q).find("not inside the domain"), std::string::npos);
  q = p;
  q.stride_y = 0;
  EXPECT_NE(message(q).find("a stride is 0"), std::string::npos);
  // A flag field is not a field, and a field is not a flag field.
  try {
    a->put_field("FIELD_DENS", p);
    ADD_FAILURE() << "put_field took integer flags";
  } catch (const povstream::AdaptorError& e) {
    EXPECT_NE(std::string(e.what()).find("flag fields go to put_flags"), std::string::npos) << e.what();
  }
  EXPECT_EQ(message(p), "accepted");
  a->end_frame();
}

// A u8 flag field cannot carry 256 (SOLID): rather than a CellField that never selects a cell, put_flags
// says so, naming the CellField, the value and the type; a u16 field of the same cells is taken.
TEST(AdaptorCellField, AFlagValueWiderThanTheFlagFieldIsAnError) {
  TempDir dir;
  auto a = open_cells(dir, unused_endpoint(), R"(
lbm { domain <8,6,4>; }
povray { close_timeout 1; CellField { flag { value 1; } flag { value SOLID; } } CellField { field WIDE; flag { value 65536; } } }
)");
  ASSERT_TRUE(a->begin_frame(0));
  auto narrow = channel_flags<std::uint8_t>();
  try {
    a->put_flags("FLAG_FIELD", narrow.patch(POVSTREAM_UINT8));
    ADD_FAILURE() << "a u8 flag field was taken for the value 256";
  } catch (const povstream::AdaptorError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("put_flags('FLAG_FIELD'): CellField 0 ("), std::string::npos) << m;
    EXPECT_NE(m.find("cells.prm:3:"), std::string::npos) << m;
    EXPECT_NE(m.find("flag 1 has value SOLID = 256, which needs a u16 or u32 flag field; this one is u8"),
              std::string::npos)
        << m;
  }
  auto wide = channel_flags<std::uint16_t>();
  a->put_flags("FLAG_FIELD", wide.patch(POVSTREAM_UINT16));
  try {
    a->put_flags("WIDE", wide.patch(POVSTREAM_UINT16));
    ADD_FAILURE() << "a u16 flag field was taken for the value 65536";
  } catch (const povstream::AdaptorError& e) {
    EXPECT_NE(std::string(e.what()).find("CellField 1 ("), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("value 65536, which needs a u32 flag field; this one is u16"),
              std::string::npos)
        << e.what();
  }
  a->end_frame();
}

// --- Flag names the solver gives at run time (name_flag) ---------------------------------------------------

// waLBerla hands out bits in registration order: NoSlip is 2 in this u8 field. Cells where
// (i + 2j + 3k) % 5 == 0 carry NoSlip, the others Fluid; y = 6 also carries bit 8 (Inflow).
Flags<std::uint8_t> walberla_flags() {
  Flags<std::uint8_t> fl;
  for (int k = 1; k <= 4; ++k)
    for (int j = 1; j <= 6; ++j)
      for (int i = 1; i <= 8; ++i)
        fl.at(i, j, k) = std::uint8_t(((i + 2 * j + 3 * k) % 5 == 0 ? 2 : 1) | (j == 6 ? 8 : 0));
  return fl;
}

const char* kNamedPrm = R"(
lbm { domain <8,6,4>; }
povray { close_timeout 5;
  CellField { x L 2..7; flag { value NOSLIP; } flag { value fluid; } flag { value 9; } flag { value WALL; } }
  CellField { field OTHER; flag { value NOSLIP; } }
}
)";

// What f threw, with the parameter file's directory left out ("cells.prm:4:3").
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const povstream::AdaptorError& e) {
    return std::regex_replace(std::string(e.what()), std::regex("[^ (]*/cells\\.prm"), "cells.prm");
  }
  return "no error";
}

TEST(AdaptorFlagNames, ANameSelectsTheBitsTheSolverGaveIt) {
  TestServer server;
  TempDir dir;
  auto a = open_cells(dir, server.endpoint(), kNamedPrm);
  a->name_flag("FLAG_FIELD", "Fluid", 1);
  a->name_flag("FLAG_FIELD", "NoSlip", 2);
  a->name_flag("FLAG_FIELD", "Inflow", 8);
  a->name_flag("FLAG_FIELD", "Wall", 2 | 8);  // a mask of several bits: the cells that have both
  a->name_flag("FLAG_FIELD", "no_slip", 2);   // the same name (canonically) and bits again: nothing changes
  auto fl = walberla_flags();
  auto wide = channel_flags<std::uint16_t>();  // OTHER: no names, so NOSLIP is the built-in 256
  ASSERT_TRUE(a->begin_frame(0));
  a->put_flags("FLAG_FIELD", fl.patch(POVSTREAM_UINT8));
  a->put_flags("OTHER", wide.patch(POVSTREAM_UINT16));
  a->end_frame();
  a->close();
  const auto cells = cell_payloads(server.messages());
  ASSERT_EQ(cells.size(), 5u);
  const int lo[3] = {2, 1, 1}, hi[3] = {7, 6, 4};
  const std::uint32_t bits[4] = {2, 1, 9, 10};
  for (const auto& c : cells) {
    ASSERT_FALSE(c.p.unchanged());
    if (c.p.item() == 1) {
      const int all_lo[3] = {1, 1, 1}, all_hi[3] = {8, 6, 4};
      EXPECT_EQ(c.mask(), expected_mask(wide, 256, all_lo, all_hi));
      continue;
    }
    const auto m = c.mask();
    EXPECT_EQ(m, expected_mask(fl, bits[c.p.sub()], lo, hi)) << "flag " << c.p.sub();
    EXPECT_GT(std::count(m.begin(), m.end(), 1), 0) << "flag " << c.p.sub() << " selects no cell";
  }
  // Flag 0 is exactly the cells with bit 2 (the NoSlip cells), counted independently.
  int noslip = 0;
  for (int k = 1; k <= 4; ++k)
    for (int j = 1; j <= 6; ++j)
      for (int i = 2; i <= 7; ++i) noslip += (i + 2 * j + 3 * k) % 5 == 0;
  for (const auto& c : cells)
    if (c.p.item() == 0 && c.p.sub() == 0) {
      const auto m = c.mask();
      EXPECT_EQ(std::count(m.begin(), m.end(), 1), noslip);
    }
}

TEST(AdaptorFlagNames, WithoutNamesTheBuiltInValueApplies) {
  TempDir dir;
  auto a = open_cells(dir, unused_endpoint(), R"(
lbm { domain <8,6,4>; }
povray { close_timeout 1;
  CellField { flag { value NOSLIP; } }
}
)");
  auto fl = walberla_flags();
  ASSERT_TRUE(a->begin_frame(0));
  const std::string m = error_of([&] { a->put_flags("FLAG_FIELD", fl.patch(POVSTREAM_UINT8)); });
  EXPECT_NE(
      m.find("put_flags('FLAG_FIELD'): CellField 0 (cells.prm:4:3) flag 0 has value NOSLIP = 256, which "
             "needs a u16 or u32 flag field; this one is u8"),
      std::string::npos)
      << m;
  auto wide = channel_flags<std::uint16_t>();
  EXPECT_EQ(error_of([&] { a->put_flags("FLAG_FIELD", wide.patch(POVSTREAM_UINT16)); }), "no error");
  a->end_frame();
}

TEST(AdaptorFlagNames, ANameTheSolverDidNotGiveIsAnErrorNamingTheClosest) {
  TempDir dir;
  auto a = open_cells(dir, unused_endpoint(), R"(
lbm { domain <8,6,4>; }
povray { close_timeout 1;
  CellField { flag { value NOSLP; } }
  CellField { field OTHER; flag { value SOLID; } }
  CellField { field THIRD; flag { value GRANITE; } }
}
)");
  a->name_flag("FLAG_FIELD", "Fluid", 1);
  a->name_flag("FLAG_FIELD", "NoSlip", 2);
  a->name_flag("OTHER", "NoSlip", 2);
  auto fl = walberla_flags();
  ASSERT_TRUE(a->begin_frame(0));
  std::string m = error_of([&] { a->put_flags("FLAG_FIELD", fl.patch(POVSTREAM_UINT8)); });
  EXPECT_NE(
      m.find("put_flags('FLAG_FIELD'): CellField 0 (cells.prm:4:3) flag 0 (cells.prm:4:15) value NOSLP: "
             "the solver named no flag 'NOSLP' in FLAG_FIELD (it named Fluid 1, NoSlip 2); did you mean "
             "'NoSlip'?"),
      std::string::npos)
      << m;
  // Once the solver names a field's flags, the built-in names do not apply to it.
  m = error_of([&] { a->put_flags("OTHER", fl.patch(POVSTREAM_UINT8)); });
  EXPECT_NE(
      m.find("CellField 1 (cells.prm:5:3) flag 0 (cells.prm:5:28) value SOLID: the solver named no flag "
             "'SOLID' in OTHER (it named NoSlip 2)"),
      std::string::npos)
      << m;
  // Neither named by the solver nor built in.
  m = error_of([&] { a->put_flags("THIRD", fl.patch(POVSTREAM_UINT8)); });
  EXPECT_NE(m.find("value GRANITE: 'GRANITE' is no built-in flag name and the solver named no flag of THIRD"),
            std::string::npos)
      << m;
  // A put that failed on a name resolved nothing: the names may still be given, and the next put uses them.
  a->name_flag("THIRD", "Granite", 4);
  EXPECT_EQ(error_of([&] { a->put_flags("THIRD", fl.patch(POVSTREAM_UINT8)); }), "no error");
  a->end_frame();
}

TEST(AdaptorFlagNames, NamesAreFixedAtTheFlagFieldsFirstPut) {
  TempDir dir;
  auto a = open_cells(dir, unused_endpoint(), kNamedPrm);
  EXPECT_NE(error_of([&] { a->name_flag("FLAG_FIELD", "NoSlip", 0); }).find("a flag's bits are never 0"),
            std::string::npos);
  EXPECT_NE(error_of([&] { a->name_flag("FLAG_FIELD", "__", 2); }).find("the flag's name is empty"),
            std::string::npos);
  EXPECT_NE(error_of([&] { a->name_flag("", "NoSlip", 2); }).find("the flag field's name is empty"),
            std::string::npos);
  a->name_flag("FLAG_FIELD", "NoSlip", 2);
  EXPECT_NE(error_of([&] {
              a->name_flag("FLAG_FIELD", "NOSLIP", 4);
            }).find("name_flag('FLAG_FIELD', 'NOSLIP', 4): NoSlip is already 2 in FLAG_FIELD"),
            std::string::npos);
  a->name_flag("FLAG_FIELD", "Fluid", 1);
  a->name_flag("FLAG_FIELD", "Wall", 10);
  auto fl = walberla_flags();
  ASSERT_TRUE(a->begin_frame(0));
  a->put_flags("FLAG_FIELD", fl.patch(POVSTREAM_UINT8));
  a->end_frame();
  const std::string m = error_of([&] { a->name_flag("FLAG_FIELD", "Inflow", 8); });
  EXPECT_NE(m.find("name_flag('FLAG_FIELD', 'Inflow', 8): the flag field FLAG_FIELD was already put "
                   "(put_flags): name its flags after open and before its first put_flags"),
            std::string::npos)
      << m;
  EXPECT_NE(m.find("[povstream adaptor rank 0]"), std::string::npos) << m;
  a->name_flag("OTHER", "NoSlip", 2);   // a field not yet put may still be named
  a->name_flag("UNSEEN", "NoSlip", 2);  // and one no CellField shows
}

TEST(AdaptorFlagNames, ResolvedBitsAreCheckedLikeIntegers) {
  TempDir dir;
  auto a = open_cells(dir, unused_endpoint(), R"(
lbm { domain <8,6,4>; }
povray { close_timeout 1;
  CellField { flag { value NOSLIP; } flag { value 2; } }
  CellField { field WIDE; flag { value HIGH; } }
  CellField { field U8; flag { value BIG; } }
}
)");
  a->name_flag("FLAG_FIELD", "NoSlip", 2);
  a->name_flag("WIDE", "High", std::uint64_t(1) << 40);
  a->name_flag("U8", "Big", 512);
  auto fl = walberla_flags();
  ASSERT_TRUE(a->begin_frame(0));
  std::string m = error_of([&] { a->put_flags("FLAG_FIELD", fl.patch(POVSTREAM_UINT8)); });
  EXPECT_NE(
      m.find("flag 1 (cells.prm:4:38) value 2 is 2, as is flag 0 (cells.prm:4:15) value NOSLIP: two flags "
             "of a CellField select the same cells"),
      std::string::npos)
      << m;
  m = error_of([&] { a->put_flags("WIDE", fl.patch(POVSTREAM_UINT8)); });
  EXPECT_NE(
      m.find("value HIGH is 1099511627776, which needs a 64-bit (u64) flag field; povstream takes u8, u16 "
             "and u32 flag fields"),
      std::string::npos)
      << m;
  m = error_of([&] { a->put_flags("U8", fl.patch(POVSTREAM_UINT8)); });
  EXPECT_NE(m.find("flag 0 has value BIG = 512, which needs a u16 or u32 flag field; this one is u8"),
            std::string::npos)
      << m;
  a->end_frame();
}

}  // namespace

namespace {

povstream_object sphere(std::uint64_t id, double x, double y, double z) {
  povstream_object o{};
  o.id = id;
  o.shape = POVSTREAM_SPHERE;
  o.vis_type = 1;
  o.size[0] = 0.5;
  o.position[0] = x, o.position[1] = y, o.position[2] = z;
  o.rotation[0] = 1.0;
  o.velocity[0] = 0.25;
  o.angular_velocity[2] = 0.125;
  o.force[0] = 1.0, o.force[1] = -2.0, o.force[2] = 3.0;
  return o;
}

struct ObjectPayload {
  povstream::wire::Payload p;
  std::vector<double> values;
};

std::vector<ObjectPayload> object_payloads(const std::vector<std::vector<std::string>>& msgs) {
  std::vector<ObjectPayload> out;
  for (const auto& m : msgs) {
    const auto h = header_of(m[0]);
    if (!h.has_payload() || h.payload().kind() != povstream::wire::PAYLOAD_KIND_OBJECTS) continue;
    ObjectPayload o{h.payload(), {}};
    EXPECT_EQ(m.size(), 2u);
    if (m.size() == 2) {
      o.values.resize(m[1].size() / sizeof(double));
      std::memcpy(o.values.data(), m[1].data(), o.values.size() * sizeof(double));
      EXPECT_EQ(m[1].size() % sizeof(double), 0u);
    }
    out.push_back(std::move(o));
  }
  return out;
}

}  // namespace

// Records of 22 doubles, one payload per call, patch = the call's number in the frame; the layout of
// povstream.proto, the quaternion normalized.
TEST(AdaptorObjects, RecordsTravelToARealServerInTheDocumentedLayout) {
  TestServer server;
  TempDir dir;
  auto a = open_adaptor(dir, server.endpoint());
  povstream_object box = sphere(1ull << 52, 1.5, 2.5, 3.5);
  box.shape = POVSTREAM_BOX;
  box.vis_type = 0;
  box.size[0] = 1, box.size[1] = 2, box.size[2] = 3;
  const double s = 1.0005;  // within the tolerance: normalized
  box.rotation[0] = s * std::cos(0.3), box.rotation[3] = s * std::sin(0.3);
  povstream_object plane = sphere(9, 0, 0, 1);
  plane.shape = POVSTREAM_PLANE;
  plane.size[0] = std::nan("");  // unused by a plane: ignored, travels as 0
  const povstream_object first[2] = {sphere(7, 4, 3, 2), box};
  for (int step = 0; step < 10; step += 5) {
    ASSERT_TRUE(a->begin_frame(step));
    EXPECT_EQ(a->put_objects(first, 2), 0u);
    EXPECT_EQ(a->put_objects(&plane, 1), 0u);
    EXPECT_EQ(a->put_objects(nullptr, 0), 0u) << "nothing to put: nothing sent";
    EXPECT_EQ(a->last_objects_error(), "");
    EXPECT_EQ(a->end_frame(), povstream::FrameStatus::Ok);
  }
  a->close();
  EXPECT_EQ(a->stats().frames_delivered, 2u);
  EXPECT_EQ(a->stats().objects_rejected, 0u);
  const auto got = object_payloads(server.messages());
  ASSERT_EQ(got.size(), 4u);
  for (std::size_t k = 0; k < got.size(); ++k) {
    const auto& p = got[k].p;
    EXPECT_EQ(p.frame(), k / 2);
    EXPECT_EQ(p.item(), 0u);
    EXPECT_EQ(p.patch(), k % 2) << "the call's number within the frame";
    EXPECT_EQ(p.encoding(), povstream::wire::ENCODING_RAW);
    EXPECT_EQ(p.type(), povstream::wire::VALUE_TYPE_FLOAT64);
    EXPECT_EQ(p.components(), 22u);
    ASSERT_EQ(p.extent_case(), povstream::wire::Payload::kRecords);
    EXPECT_EQ(p.records(), k % 2 == 0 ? 2u : 1u);
    ASSERT_EQ(got[k].values.size(), 22u * p.records());
  }
  const auto& v = got[0].values;
  EXPECT_EQ(rec::get_id(v.data()), 7u) << "the id's bits in slot 0";
  const std::vector<double> want_sphere = {1, 1,    0.5, 0, 0, 4, 3,     2, 1,  0, 0,
                                           0, 0.25, 0,   0, 0, 0, 0.125, 1, -2, 3};
  EXPECT_EQ(std::vector<double>(v.begin() + 1, v.begin() + 22), want_sphere);
  const double* b = v.data() + 22;
  EXPECT_EQ(rec::get_id(b), 1ull << 52);
  EXPECT_EQ(b[1], 2.0);
  EXPECT_EQ(b[2], 0.0);
  EXPECT_EQ(std::vector<double>(b + 3, b + 9), (std::vector<double>{1, 2, 3, 1.5, 2.5, 3.5}));
  EXPECT_NEAR(b[9], std::cos(0.3), 1e-15);
  EXPECT_NEAR(b[12], std::sin(0.3), 1e-15);
  EXPECT_NEAR(b[9] * b[9] + b[12] * b[12], 1.0, 1e-15);
  const auto& pl = got[1].values;
  EXPECT_EQ(pl[1], 5.0);
  EXPECT_EQ(std::vector<double>(pl.begin() + 3, pl.begin() + 6), (std::vector<double>{0, 0, 0}));
}

// Every uint64 is an id (mesa_pd puts the owning rank into a UID's top bits): each travels as its 64 bits,
// 2^53 and 2^53 + 1 (one double) as two ids, ids whose bits spell a NaN or an infinity as ids.
TEST(AdaptorObjects, EveryUint64IdTravelsExactly) {
  TestServer server;
  TempDir dir;
  auto a = open_adaptor(dir, server.endpoint());
  const std::vector<std::uint64_t> ids = {0,
                                          1ull << 53,
                                          (1ull << 53) + 1,
                                          (1ull << 63) | 5,
                                          0x7ff0000000000000ull,  // +inf as a double
                                          0x7ff8000000000001ull,  // a NaN
                                          ~0ull};
  std::vector<povstream_object> objs;
  for (std::uint64_t id : ids) objs.push_back(sphere(id, 1, 1, 1));
  ASSERT_TRUE(a->begin_frame(0));
  EXPECT_EQ(a->put_objects(objs.data(), objs.size()), 0u) << a->last_objects_error();
  EXPECT_EQ(a->end_frame(), povstream::FrameStatus::Ok);
  a->close();
  EXPECT_EQ(a->stats().objects_rejected, 0u);
  const auto got = object_payloads(server.messages());
  ASSERT_EQ(got.size(), 1u);
  ASSERT_EQ(got[0].values.size(), ids.size() * rec::kDoubles);
  for (std::size_t i = 0; i < ids.size(); ++i)
    EXPECT_EQ(rec::get_id(got[0].values.data() + i * rec::kDoubles), ids[i]) << i;
}

// Every kind of bad object is refused on the rank with its index, id and cause, counted, and the valid
// ones of the same call still travel; the frame is not dropped.
TEST(AdaptorObjects, InvalidObjectsAreRejectedCountedAndNamedTheRestTravel) {
  TestServer server;
  TempDir dir;
  auto a = open_adaptor(dir, server.endpoint());
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<povstream_object> objs;
  std::vector<std::string> causes;
  auto bad = [&](povstream_object o, const std::string& cause) {
    objs.push_back(o);
    causes.push_back(cause);
  };
  objs.push_back(sphere(1, 1, 1, 1));  // valid
  causes.push_back("");
  auto o = sphere(2, 1, 1, 1);
  o.position[1] = std::nan("");
  bad(o, "position[1] is nan");
  o = sphere(3, 1, 1, 1);
  o.force[2] = -inf;
  bad(o, "force[2] is -inf");
  o = sphere(4, 1, 1, 1);
  o.shape = 9;
  bad(o, "unknown shape 9");
  o = sphere(5, 1, 1, 1);
  o.size[0] = 0;
  bad(o, "size[0] is 0 (must be positive)");
  o = sphere(6, 1, 1, 1);
  o.rotation[0] = 1.01;
  bad(o, "has norm 1.01");
  o = sphere(7, 1, 1, 1);
  o.velocity[0] = inf;
  bad(o, "velocity[0] is inf");
  o = sphere(8, 1, 1, 1);
  o.vis_type = -1;
  bad(o, "vis_type -1 is negative (0 = none)");
  o = sphere(10, 1, 1, 1);
  o.shape = POVSTREAM_CAPSULE;
  o.size[1] = 0;  // a capsule without a cylindrical part: a sphere, valid
  objs.push_back(o);
  causes.push_back("");
  o = sphere(11, 1, 1, 1);
  o.shape = POVSTREAM_BOX;
  o.size[1] = 1, o.size[2] = -1;
  bad(o, "size[2] is -1 (must be positive)");
  o = sphere(12, 1, 1, 1);
  o.rotation[2] = std::nan("");
  bad(o, "rotation[2] is nan");

  testing::internal::CaptureStderr();
  ASSERT_TRUE(a->begin_frame(0));
  EXPECT_EQ(a->put_objects(objs.data(), objs.size()), 9u);
  const std::string err = a->last_objects_error();
  EXPECT_EQ(a->end_frame(), povstream::FrameStatus::Ok) << "a rejected object does not cost the frame";
  EXPECT_EQ(a->stats().objects_rejected, 9u);
  const std::string log = testing::internal::GetCapturedStderr();
  // Eight named, the ninth counted.
  const auto lines = lines_with(err, "put_objects: object ");
  ASSERT_EQ(lines.size(), 8u) << err;
  std::size_t line = 0;
  for (std::size_t i = 0; i < objs.size() && line < 8; ++i) {
    if (causes[i].empty()) continue;
    EXPECT_NE(lines[line].find("[povstream adaptor rank 0] put_objects: object " + std::to_string(i) +
                               " (id " + std::to_string(objs[i].id) + ") rejected: "),
              std::string::npos)
        << lines[line];
    EXPECT_NE(lines[line].find(causes[i]), std::string::npos) << lines[line];
    ++line;
  }
  EXPECT_NE(err.find("... and 1 more objects rejected"), std::string::npos) << err;
  EXPECT_EQ(lines_with(log, "9 object(s) rejected (9 so far)").size(), 1u) << log;

  // The next call without bad objects clears the error.
  ASSERT_TRUE(a->begin_frame(5));
  EXPECT_EQ(a->put_objects(objs.data(), 1), 0u);
  EXPECT_EQ(a->last_objects_error(), "");
  a->end_frame();
  a->close();
  EXPECT_EQ(a->stats().frames_delivered, 2u);
  const auto got = object_payloads(server.messages());
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].p.records(), 2u) << "the valid ones of the call";
  EXPECT_EQ(rec::get_id(got[0].values.data()), 1u);
  EXPECT_EQ(rec::get_id(got[0].values.data() + 22), 10u);
  EXPECT_EQ(got[1].p.records(), 1u);
}

TEST(AdaptorObjects, CallsOutsideAFrameOrWithoutObjectsAreErrors) {
  TempDir dir;
  auto a = open_adaptor(dir, unused_endpoint());
  const povstream_object o = sphere(1, 1, 1, 1);
  EXPECT_THROW(a->put_objects(&o, 1), povstream::AdaptorError);
  ASSERT_TRUE(a->begin_frame(0));
  try {
    a->put_objects(nullptr, 3);
    FAIL() << "took NULL objects";
  } catch (const povstream::AdaptorError& e) {
    EXPECT_NE(std::string(e.what()).find("objects is NULL with count 3"), std::string::npos) << e.what();
  }
  a->end_frame();
}

// ---- The stream survives the server: asked again, reconnected, gone (issue 12) ----

namespace {

const char* kResyncPrm = R"(
lbm { domain <8,6,4>; }
povray {
  close_timeout 5;
  heartbeat %HEARTBEAT%;
  server_timeout %TIMEOUT%;
  DensField { x L 0..'domainX'; y L 0..'domainY'; z L 0..'domainZ'; field FIELD_DENS; range 0.9..1.1; precision 2; }
  CellField { x L 2..7; flag { value 256; } }
}
)";

std::unique_ptr<povstream::Adaptor> open_resync(const TempDir& dir, const std::string& endpoint,
                                                double heartbeat = 1, double timeout = 5) {
  std::string text = kResyncPrm;
  text.replace(text.find("%HEARTBEAT%"), 11, std::to_string(heartbeat));
  text.replace(text.find("%TIMEOUT%"), 9, std::to_string(timeout));
  povstream::AdaptorOptions o;
  o.parameter_file = dir.file("resync.prm", text);
  o.domain = {8, 6, 4};
  o.endpoint = endpoint;
  return povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>());
}

// One frame of the run above: densities and the static flags.
void put_frame(povstream::Adaptor& a, std::int64_t step, Flags<std::uint16_t>& fl) {
  static std::vector<float> dens(10 * 8 * 6, 1.0f);
  const int lo[3] = {1, 1, 1}, hi[3] = {8, 6, 4};
  povstream_patch d;
  povstream_patch_contiguous(&d, lo, hi, 1, dens.data(), POVSTREAM_FLOAT32, 1, 0);
  ASSERT_TRUE(a.begin_frame(step));
  a.put_field("FIELD_DENS", d);
  a.put_flags("FLAG_FIELD", fl.patch(POVSTREAM_UINT16));
  a.end_frame();
}

// What a server heard from a rank, message by message: "hello", "hello again before N", "config",
// "dens N", "mask N whole" / "mask N unchanged", "end N", "bye", "heartbeat".
std::vector<std::string> story(const std::vector<std::vector<std::string>>& msgs) {
  std::vector<std::string> out;
  for (const auto& m : msgs) {
    const auto h = header_of(m[0]);
    if (h.has_hello())
      out.push_back(h.hello().resent() ? "hello again before " + std::to_string(h.hello().next_frame())
                                       : "hello");
    else if (h.has_config())
      out.push_back("config");
    else if (h.has_payload() && h.payload().kind() == povstream::wire::PAYLOAD_KIND_CELLFIELD)
      out.push_back("mask " + std::to_string(h.payload().frame()) +
                    (h.payload().unchanged() ? " unchanged" : " whole"));
    else if (h.has_payload())
      out.push_back("dens " + std::to_string(h.payload().frame()));
    else if (h.has_end_of_frame())
      out.push_back("end " + std::to_string(h.end_of_frame().frame()));
    else if (h.has_bye())
      out.push_back("bye");
    else if (h.has_heartbeat())
      out.push_back("heartbeat");
  }
  return out;
}

std::vector<std::string> without_heartbeats(std::vector<std::string> s) {
  s.erase(std::remove(s.begin(), s.end(), "heartbeat"), s.end());
  return s;
}

}  // namespace

// A server that does not know the run (it was restarted, or replaced another) answers with Ack.resend:
// the rank says Hello again before its next frame's payloads, rank 0 sends its Config, the masks go whole.
TEST(AdaptorResync, AnAckAskingForTheRunAgainBringsHelloConfigAndWholeMasks) {
  TestServer server(TestServer::Answer::ResendOnce, /*ack_every_frame=*/true);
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
  auto first = std::make_unique<TestServer>(TestServer::Answer::Povstream, true, "tcp://127.0.0.1:*", 11);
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
  TestServer second(TestServer::Answer::Povstream, true, endpoint, 22);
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
  auto first = std::make_unique<TestServer>(TestServer::Answer::Povstream, true, "tcp://127.0.0.1:*", 11);
  const std::string endpoint = first->endpoint();
  auto a = open_resync(dir, endpoint, /*heartbeat=*/0.2, /*timeout=*/2);
  auto fl = channel_flags<std::uint16_t>();
  for (std::int64_t frame = 0; frame < 3; ++frame) put_frame(*a, frame, fl);
  for (int i = 0; i < 30000 && a->stats().frames_delivered < 3; ++i)
    std::this_thread::sleep_for(milliseconds(2));
  ASSERT_EQ(a->stats().frames_delivered, 3u) << "the first server confirmed its frames";
  testing::internal::CaptureStderr();
  first.reset();  // its socket closes: the connection is lost
  for (int i = 0; i < 30000 && a->stats().server_alive == 1; ++i) std::this_thread::sleep_for(milliseconds(2));
  ASSERT_EQ(a->stats().server_alive, 0) << "the rank did not notice that the connection was lost";
  std::thread closing([&] { a->close(); });
  // Longer than close waits without progress for a server that never answered.
  std::this_thread::sleep_for(milliseconds(1500));
  std::optional<TestServer> second;
  second.emplace(TestServer::Answer::Restarted, true, endpoint, 22);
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
  TestServer server(TestServer::Answer::Never);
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
  TestServer server;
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

namespace {

// The cell size the server was told (rank 0's Config), once the adaptor has closed.
double config_dx(const TestServer& server) {
  for (const auto& m : server.messages())
    if (const auto h = header_of(m[0]); h.has_config()) return h.config().dx();
  ADD_FAILURE() << "no Config arrived";
  return 0;
}

const char* kDxPrm = R"(
lbm { domain <8,6,4>; dx 0.5; }
povray { close_timeout 5; camera { position <2,1.5,10>; lookAt L <4,3,2>; } }
)";

// `povstream check` takes dx from the solver's block; so does open when the solver does not pass one,
// and a solver that passes another is told, with both values and the file.
TEST(AdaptorDx, ComesFromTheSolverOrTheParameterFileAndTheTwoMustAgree) {
  TempDir dir;
  povstream::AdaptorOptions o;
  o.parameter_file = dir.file("dx.prm", kDxPrm);
  o.domain = {8, 6, 4};
  {
    TestServer server;
    o.endpoint = server.endpoint();
    povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>())->close();
    EXPECT_EQ(config_dx(server), 0.5) << "the file's dx, as povstream check uses it";
  }
  {
    TestServer server;
    o.endpoint = server.endpoint();
    o.dx = 0.5;
    povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>())->close();
    EXPECT_EQ(config_dx(server), 0.5);
  }
  o.endpoint = unused_endpoint();
  o.dx = 0.25;
  try {
    povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>());
    ADD_FAILURE() << "open took dx 0.25 against the file's dx 0.5";
  } catch (const povstream::AdaptorError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("open: dx 0.25"), std::string::npos) << m;
    EXPECT_NE(m.find("the parameter file's dx 0.5 (" + o.parameter_file + ":2:"), std::string::npos) << m;
  }
  {
    TestServer server;
    o.endpoint = server.endpoint();
    o.parameter_file = dir.file("nodx.prm", "lbm { domain <8,6,4>; }\npovray { close_timeout 5; }\n");
    o.dx = 0.25;
    povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>())->close();
    EXPECT_EQ(config_dx(server), 0.25) << "the solver's dx where the file has none";
  }
}

// The C API takes an MPI communicator: MPI is started for the tests that use it, as a singleton (no
// mpiexec), and finished at exit.
MPI_Comm mpi_world() {
  int up = 0;
  MPI_Initialized(&up);
  if (!up) {
    MPI_Init(nullptr, nullptr);
    std::atexit([] { MPI_Finalize(); });
  }
  return MPI_COMM_WORLD;
}

TEST(AdaptorCApi, OpenWithoutDxTakesTheParameterFilesDx) {
  TestServer server;
  TempDir dir;
  const std::string prm = dir.file("dx.prm", kDxPrm);
  const int domain[3] = {8, 6, 4};
  char err[512] = "";
  povstream_adaptor* a =
      povstream_open(prm.c_str(), mpi_world(), domain, server.endpoint().c_str(), err, sizeof err);
  ASSERT_NE(a, nullptr) << err;
  povstream_close(a);
  EXPECT_EQ(config_dx(server), 0.5);
}

// The solver's dx from C (and, through povstream_open_dx_f, Fortran): taken when the file agrees, refused
// with both values and the file when it does not, and refused when it is not a cell size.
TEST(AdaptorCApi, OpenDxPassesTheSolversDxAndRefusesAnotherThanTheFiles) {
  TempDir dir;
  const std::string prm = dir.file("dx.prm", kDxPrm);
  const int domain[3] = {8, 6, 4};
  char err[512] = "";
  {
    TestServer server;
    povstream_adaptor* a =
        povstream_open_dx(prm.c_str(), mpi_world(), domain, 0.5, server.endpoint().c_str(), err, sizeof err);
    ASSERT_NE(a, nullptr) << err;
    povstream_close(a);
    EXPECT_EQ(config_dx(server), 0.5);
  }
  EXPECT_EQ(
      povstream_open_dx(prm.c_str(), mpi_world(), domain, 0.1, unused_endpoint().c_str(), err, sizeof err),
      nullptr);
  EXPECT_NE(std::string(err).find("open: dx 0.1 (passed to open) is not the parameter file's dx 0.5 (" + prm +
                                  ":2:"),
            std::string::npos)
      << err;
  EXPECT_EQ(povstream_open_dx_f(prm.c_str(), MPI_Comm_c2f(mpi_world()), domain, 0.0,
                                unused_endpoint().c_str(), err, sizeof err),
            nullptr);
  EXPECT_NE(std::string(err).find("open: dx must be positive, got 0"), std::string::npos) << err;
}

// A 32^3 domain with one block of every kind of data, each larger than a queue of 0.001 MB: with such a
// queue every put_* is the one that drops its frame, whichever comes first.
struct EveryKind {
  static constexpr int n = 32, g = 1, cells = (n + 2) * (n + 2) * (n + 2);
  std::vector<float> dens = std::vector<float>(cells, 1.0f), fill = std::vector<float>(cells);
  std::vector<std::uint8_t> flags = std::vector<std::uint8_t>(cells);
  std::vector<povstream_object> objects = std::vector<povstream_object>(100);
  povstream_patch dens_patch, fill_patch, flag_patch;
  EveryKind() {
    for (int i = 0; i < cells; ++i) fill[i] = float(i % 2), flags[i] = std::uint8_t(1 + i % 2);
    const int lo[3] = {1, 1, 1}, hi[3] = {n, n, n};
    povstream_patch_contiguous(&dens_patch, lo, hi, g, dens.data(), POVSTREAM_FLOAT32, 1, 0);
    povstream_patch_contiguous(&fill_patch, lo, hi, g, fill.data(), POVSTREAM_FLOAT32, 1, 0);
    povstream_patch_contiguous(&flag_patch, lo, hi, g, flags.data(), POVSTREAM_UINT8, 1, 0);
    for (std::size_t k = 0; k < objects.size(); ++k) objects[k] = sphere(k, 16, 16, 16);
  }
  // put_field, put_flags, put_objects, put_fill_levels, in that order.
  int put(povstream_adaptor* a, int which) {
    switch (which) {
      case 0:
        return povstream_put_field(a, "FIELD_DENS", &dens_patch);
      case 1:
        return povstream_put_flags(a, "FLAG_FIELD", &flag_patch);
      case 2:
        return povstream_put_objects(a, objects.data(), objects.size());
      default:
        return povstream_put_fill_levels(a, &fill_patch, nullptr);
    }
  }
};

povstream_adaptor* open_every_kind(const TempDir& dir, double queue_mb) {
  const std::string prm = dir.file(
      "kinds.prm", "lbm { domain <32,32,32>; }\npovray { spacing 1; queue_mb " + std::to_string(queue_mb) +
                       "; close_timeout 1;\n"
                       "  DensField { field FIELD_DENS; range 0..1; precision 1; }\n"
                       "  CellField { flag { value 1; } }\n}\n"
                       "freesurface { smoothsurface 0.5; }\n");
  const int domain[3] = {EveryKind::n, EveryKind::n, EveryKind::n};
  char err[512] = "";
  povstream_adaptor* a =
      povstream_open(prm.c_str(), mpi_world(), domain, unused_endpoint().c_str(), err, sizeof err);
  EXPECT_NE(a, nullptr) << err;
  return a;
}

// One rule for every put_*: POVSTREAM_OK when the data was taken, POVSTREAM_DROPPED when the frame is
// dropped (the queue is full, so nothing of it was taken), whichever call dropped it.
TEST(AdaptorCApi, EveryPutSaysDroppedWhenItsFrameIsDropped) {
  EveryKind data;
  TempDir dir;
  {
    povstream_adaptor* a = open_every_kind(dir, 64);
    ASSERT_NE(a, nullptr);
    ASSERT_EQ(povstream_begin_frame(a, 0), 1);
    for (int which = 0; which < 4; ++which)
      EXPECT_EQ(data.put(a, which), POVSTREAM_OK) << "put " << which << ": " << povstream_last_error(a);
    EXPECT_EQ(povstream_end_frame(a, nullptr), POVSTREAM_OK);
    povstream_close(a);
  }
  povstream_adaptor* a = open_every_kind(dir, 0.001);
  ASSERT_NE(a, nullptr);
  for (int first = 0; first < 4; ++first) {
    ASSERT_EQ(povstream_begin_frame(a, first), 1);
    for (int k = 0; k < 4; ++k) {
      const int which = (first + k) % 4;
      EXPECT_EQ(data.put(a, which), POVSTREAM_DROPPED)
          << "put " << which << " after put " << first << " dropped the frame: " << povstream_last_error(a);
    }
    povstream_frame_stats st{};
    EXPECT_EQ(povstream_end_frame(a, &st), POVSTREAM_DROPPED);
    EXPECT_EQ(st.dropped, 1);
    EXPECT_EQ(st.frames_dropped, std::uint64_t(first + 1));
  }
  // Misuse is an error, dropped frame or not.
  ASSERT_EQ(povstream_begin_frame(a, 4), 1);
  EXPECT_EQ(povstream_put_field(a, "FIELD_DENS", nullptr), POVSTREAM_ERROR);
  EXPECT_EQ(povstream_put_flags(a, "FLAG_FIELD", &data.dens_patch), POVSTREAM_ERROR);
  povstream_close(a);
}

}  // namespace
