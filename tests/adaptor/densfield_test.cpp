// DensField payloads from the adaptor to a recording server: the run's messages in order, the boxes and
// patches each block ships (with the layers interpolation reads), the values as the vector field's norm.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "adaptor_support.hpp"

using namespace povstream::adaptor::test;
using namespace std::chrono;

TEST(Adaptor, StreamsHelloConfigPayloadsAndEndOfFrameToARealServer) {
  FakeServer server;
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
  FakeServer server;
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
  FakeServer server;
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
