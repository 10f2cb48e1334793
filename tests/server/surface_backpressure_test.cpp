// Meshing slower than the solver: the real adaptor (put_fill_levels, queue drop) streams to the real
// server whose FreeSurface stage is held shut. Frames wait in the writer queue (its bound), then ingest
// stops reading, ZeroMQ pushes back, and the rank drops frames and counts them; nothing grows without
// bound and, once the stage goes on, every frame is accounted for: written or discarded as dropped.
// No timing is assumed: the stage stays shut until the rank has seen its queue full.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <random>
#include <thread>

#include "povstream/adaptor.hpp"
#include "povstream/server/server.hpp"
#include "povstream/server/stages/surface_stage.hpp"

namespace fs = std::filesystem;
using namespace std::chrono;

namespace {

// The real FreeSurface stage behind a gate: write() waits until the test opens it.
struct Gate {
  std::mutex m;
  std::condition_variable cv;
  bool open = false;
  int inside = 0, most_inside = 0;
  std::uint64_t entered = 0;
};

class SlowSurface : public povstream::server::stages::SurfaceStage {
 public:
  explicit SlowSurface(Gate& g) : gate_(g) {}
  void write(const povstream::server::RunConfig& run, const povstream::server::CompleteFrame& frame,
             const std::string& out_dir, povstream::server::WrittenFrame& w) const override {
    {
      std::unique_lock<std::mutex> lock(gate_.m);
      ++gate_.entered;
      gate_.most_inside = std::max(gate_.most_inside, ++gate_.inside);
      gate_.cv.notify_all();
      gate_.cv.wait(lock, [&] { return gate_.open; });
      --gate_.inside;
    }
    SurfaceStage::write(run, frame, out_dir, w);
  }

 private:
  Gate& gate_;
};

TEST(SurfaceBackPressure, MeshingSlowerThanTheSolverQueuesWithinItsBoundThenTheRankDrops) {
  const fs::path dir = fs::temp_directory_path() / ("povstream-surface-bp-" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  Gate gate;
  povstream::server::ServeOptions o;
  o.listen = "tcp://127.0.0.1:*";
  o.out = (dir / "out").string();
  o.exit_after_run = true;
  o.writers = 1;
  o.writer_queue = 2;
  o.stages = [&] {
    std::vector<std::unique_ptr<povstream::server::Stage>> s;
    s.push_back(std::make_unique<SlowSurface>(gate));
    return s;
  };
  povstream::server::Server server(o);
  std::atomic<bool> stop{false};
  std::atomic<int> rc{-2};
  std::thread t([&] { rc = server.run(stop); });

  const std::string prm = (dir / "fs.prm").string();
  std::ofstream(prm) << "povray { queue drop; queue_mb 0.25; close_timeout 60; }\n"
                        "freesurface { smoothsurface 0.5; }\n";
  povstream::AdaptorOptions ao;
  ao.parameter_file = prm;
  ao.domain = {8, 8, 8};
  ao.endpoint = server.bound_endpoint();
  auto a = povstream::Adaptor::open(ao, std::make_unique<povstream::adaptor::SerialComm>());
  // Spray: every cell in the band, so each frame carries its 512 values.
  std::vector<float> f(512);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.01f, 0.99f);
  for (float& v : f) v = u(rng);
  const int lo[3] = {1, 1, 1}, hi[3] = {8, 8, 8};
  povstream_patch p;
  povstream_patch_contiguous(&p, lo, hi, 0, f.data(), POVSTREAM_FLOAT32, 1, 0);

  std::int64_t step = 0;
  auto frame = [&] {
    ASSERT_TRUE(a->begin_frame(step++));
    a->put_fill_levels(p);
    a->end_frame();
  };
  // Until the rank's queue is full: bounded, since the stage holds the first frame and ingest stops
  // reading once the writer queue is full. A server that kept reading into memory would never push back.
  constexpr std::int64_t kMostFrames = 400000;
  while (a->stats().frames_dropped == 0 && step < kMostFrames) frame();
  ASSERT_GT(a->stats().frames_dropped, 0u) << step << " frames and the rank never felt the slow stage";
  for (int i = 0; i < 20; ++i) frame();
  {
    // The one writer takes the first frame when it next looks at the queue (it may not have yet).
    std::unique_lock<std::mutex> lock(gate.m);
    gate.cv.wait_for(lock, seconds(300), [&] { return gate.entered > 0; });
    EXPECT_EQ(gate.most_inside, 1) << "one writer: one frame in the stage at a time";
    EXPECT_EQ(gate.entered, 1u);
    EXPECT_EQ(server.counters().frames_written, 0u);
    gate.open = true;
  }
  gate.cv.notify_all();
  // Every frame reaches the server, written or (its EndOfFrame says dropped) discarded, before the rank
  // closes: close gives up after a second without progress, which a loaded machine can take.
  const std::uint64_t produced = a->stats().frames_produced;
  for (auto end = steady_clock::now() + seconds(300); steady_clock::now() < end;) {
    const auto c = server.counters();
    if (c.frames_written + c.frames_discarded >= produced) break;
    std::this_thread::sleep_for(milliseconds(20));
  }
  a->close();
  t.join();
  ASSERT_EQ(rc, 0);
  const auto st = a->stats();
  const auto c = server.counters();
  EXPECT_EQ(st.frames_produced, std::uint64_t(step));
  EXPECT_EQ(c.frames_written, st.frames_sent) << "every frame the rank sent is written";
  EXPECT_EQ(c.frames_written + c.frames_discarded, st.frames_produced)
      << "every frame is accounted for: written, or discarded as dropped by the rank";
  EXPECT_EQ(st.frames_delivered, st.frames_sent);
  EXPECT_TRUE(fs::exists(dir / "out" / "dat" / "FreeSurface_0.inc"));
  fs::remove_all(dir);
}

}  // namespace
