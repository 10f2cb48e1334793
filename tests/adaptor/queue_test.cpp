// The bounded queue and its drop policy: without a server frames drop within the queue and close returns,
// `queue block` waits at most its timeout, and every put_* of the C API says when its frame was dropped.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "adaptor_support.hpp"

using namespace povstream::adaptor::test;
using namespace std::chrono;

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

namespace {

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

}  // namespace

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
