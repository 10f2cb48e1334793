// The adaptor against a real ZeroMQ peer (or none), without MPI: SerialComm.
#include "povstream/adaptor.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <thread>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "povstream.pb.h"

namespace fs = std::filesystem;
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

std::vector<zmq::message_t> receive(zmq::socket_t& s) {
  std::vector<zmq::message_t> parts;
  if (!zmq::recv_multipart(s, std::back_inserter(parts))) throw std::runtime_error("receive timed out");
  return parts;
}

povstream::wire::Header header_of(const zmq::message_t& m) {
  povstream::wire::Header h;
  EXPECT_TRUE(h.ParseFromArray(m.data(), static_cast<int>(m.size())));
  return h;
}

}  // namespace

TEST(Adaptor, StreamsHelloConfigPatchesAndEndOfFrameToARealPeer) {
  zmq::context_t ctx;
  zmq::socket_t pull(ctx, zmq::socket_type::pull);
  pull.set(zmq::sockopt::rcvtimeo, 60000);  // bounds a hang only
  pull.bind("tcp://127.0.0.1:*");
  TempDir dir;
  const auto opened = steady_clock::now();
  auto a = open_adaptor(dir, pull.get(zmq::sockopt::last_endpoint));
  EXPECT_TRUE(a->needs_field("FIELD_VELOCITY"));
  EXPECT_FALSE(a->needs_field("FIELD_PRESSURE"));

  Velocity u;
  for (int k = 1; k <= 4; ++k)
    for (int j = 1; j <= 6; ++j)
      for (int i = 1; i <= 8; ++i) {
        u.at(0, i, j, k) = 0.1 * i;
        u.at(1, i, j, k) = 0.01 * j;
        u.at(2, i, j, k) = 0.001 * k;
      }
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
  a->close();

  auto hello = header_of(receive(pull)[0]);
  ASSERT_TRUE(hello.has_hello());
  EXPECT_EQ(hello.hello().size(), 1u);
  auto config = header_of(receive(pull)[0]);
  ASSERT_TRUE(config.has_config());
  EXPECT_EQ(config.run_id(), hello.run_id());
  EXPECT_NE(config.config().parameter_text().find("FIELD_VELOCITY"), std::string::npos);
  ASSERT_EQ(config.config().resources_size(), 1);
  EXPECT_EQ(config.config().resources(0).index(), 0u);
  EXPECT_EQ(config.config().resources(0).content(), "#declare Extra = 1;\n");
  for (int f = 0; f < 2; ++f) {
    auto parts = receive(pull);
    auto h = header_of(parts[0]);
    ASSERT_TRUE(h.has_patch());
    EXPECT_EQ(h.patch().frame(), static_cast<std::uint64_t>(f));
    EXPECT_EQ(h.patch().densfield(), 0u);
    // Only the DensField box travels: cells 3..6 x 1..6 x 2..2, as the norm of the velocity.
    const auto& b = h.patch().box();
    EXPECT_EQ(std::vector<int>({b.xlo(), b.ylo(), b.zlo(), b.xhi(), b.yhi(), b.zhi()}),
              std::vector<int>({3, 1, 2, 6, 6, 2}));
    ASSERT_EQ(parts.size(), 2u);
    ASSERT_EQ(parts[1].size(), 4u * 6u * 1u * sizeof(double));
    const double* v = parts[1].data<double>();
    for (int j = 1; j <= 6; ++j)
      for (int i = 3; i <= 6; ++i) {
        const double want = std::sqrt(0.01 * i * i + 1e-4 * j * j + 1e-6 * 4);
        EXPECT_DOUBLE_EQ(v[(j - 1) * 4 + (i - 3)], want);
      }
    auto e = header_of(receive(pull)[0]);
    ASSERT_TRUE(e.has_end_of_frame());
    EXPECT_EQ(e.end_of_frame().frame(), static_cast<std::uint64_t>(f));
    EXPECT_EQ(e.end_of_frame().step(), 5 * f);
    EXPECT_EQ(e.end_of_frame().patches(), 1u);
    EXPECT_FALSE(e.end_of_frame().dropped());
  }
  auto bye = header_of(receive(pull)[0]);
  ASSERT_TRUE(bye.has_bye());
  EXPECT_EQ(bye.bye().frames_sent(), 2u);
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
  o.parameter_file = dir.file("s.prm", "povray { server tcp://127.0.0.1:1; }\n");
  unsetenv("POVSTREAM_ENDPOINT");
  EXPECT_EQ(povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>())->endpoint(),
            "tcp://127.0.0.1:1");
  setenv("POVSTREAM_ENDPOINT", "tcp://127.0.0.1:2", 1);
  EXPECT_EQ(povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>())->endpoint(),
            "tcp://127.0.0.1:2");
  o.endpoint = "tcp://127.0.0.1:3";
  EXPECT_EQ(povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>())->endpoint(),
            "tcp://127.0.0.1:3");
  unsetenv("POVSTREAM_ENDPOINT");
}
