// Rendering an old frame after newer ones with another set of patches (layout patches) still shows the
// old frame's data and layout: everything that can change between frames is selected by `timestep`.
// The real server writes the frames; the real POV-Ray reads the scene and evaluates the DensField's
// FIELD_ function at every cell centre (#write to a file), for an old and for the newest frame.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "povstream/scene/atomic_file.hpp"
#include "povstream/server/server.hpp"
#include "wire_client.hpp"

namespace fs = std::filesystem;
using namespace std::chrono;
using povstream::server::test::box;
using povstream::server::test::WireClient;

namespace {

constexpr std::uint64_t kRun = 0x1a7e, kDigest = 0xd16e57;
constexpr int kNx = 6, kNy = 4, kNz = 2;

const char* kPrm = R"(
povray {
  layout patches;
  DensField { x L 0..'domainX'; y L 0..'domainY'; z L 0..'domainZ'; field FIELD_DENS; range 0..100; precision 2; }
  camera { position L <3,2,20>; lookAt L <3,2,1>; pointlight { position L <3,2,20>; } }
}
)";

// The value of cell (i, j, k) in frame f as rank r sends it.
double value(int f, int r, int i, int j, int k) {
  return 10 * f + 40 * r + i + 0.5 * j + 0.25 * k;
}

std::vector<double> cells(const povstream::config::CellBox& b, int f, int r) {
  std::vector<double> v;
  for (int k = b.lo[2]; k <= b.hi[2]; ++k)
    for (int j = b.lo[1]; j <= b.hi[1]; ++j)
      for (int i = b.lo[0]; i <= b.hi[0]; ++i) v.push_back(value(f, r, i, j, k));
  return v;
}

// FIELD_DENS0 at every cell centre of frame `timestep`, as POV-Ray computes it: [k][j][i].
std::vector<double> evaluate(const fs::path& out, int timestep, std::string* log) {
  std::ofstream(out / "probe.pov")
      << "#include \"Globals.inc\"\n"
         "#fopen probe_out \"probe.txt\" write\n"
         "#for (k, 1, "
      << kNz << ") #for (j, 1, " << kNy << ") #for (i, 1, " << kNx
      << ")\n"
         "  #write (probe_out, str(FIELD_DENS0(i - 0.5, k - 0.5, j - 0.5), 0, 6), \"\\n\")\n"
         "#end #end #end\n"
         "#fclose probe_out\n"
         "camera { location <3, 20, 2> look_at <3, 0, 2> }\n";
  fs::remove(out / "probe.txt");
  const std::string cmd = "cd '" + out.string() + "' && '" POVRAY_EXECUTABLE "' -D +W8 +H8 " +
                          "Declare=timestep=" + std::to_string(timestep) +
                          " +Iprobe.pov +Oprobe.png > probe.log 2>&1 < /dev/null";
  const int status = std::system(cmd.c_str());
  *log = povstream::scene::read_file((out / "probe.log").string());
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || !fs::exists(out / "probe.txt")) return {};
  std::vector<double> v;
  std::ifstream in(out / "probe.txt");
  for (double x; in >> x;) v.push_back(x);
  return v;
}

}  // namespace

TEST(FrameLayout, AnOldFrameRendersWithItsOwnPatchesAfterTheLayoutChanged) {
  const fs::path dir = fs::temp_directory_path() / ("povstream-layout-" + std::to_string(getpid()));
  fs::remove_all(dir);
  const fs::path out = dir / "out";
  povstream::server::ServeOptions o;
  o.listen = "tcp://127.0.0.1:*";
  o.out = out.string();
  o.exit_after_run = true;
  povstream::server::Server server(o);
  std::atomic<bool> stop{false};
  std::atomic<int> rc{-2};
  std::thread t([&] { rc = server.run(stop); });
  {
    WireClient r0(server.bound_endpoint(), 0, kRun), r1(server.bound_endpoint(), 1, kRun);
    r0.hello(2, kDigest);
    r1.hello(2, kDigest);
    r0.config(kPrm, {kNx, kNy, kNz}, kDigest);
    // Frames 0..2: rank 0 holds x 1..3, rank 1 x 4..6. Frames 3..4: rank 0 holds everything in two
    // patches (y 1..2 and y 3..4), rank 1 nothing.
    const auto left = box({1, 1, 1}, {3, 4, 2}), right = box({4, 1, 1}, {6, 4, 2});
    const auto low = box({1, 1, 1}, {6, 2, 2}), high = box({1, 3, 1}, {6, 4, 2});
    for (int f = 0; f < 5; ++f) {
      if (f < 3) {
        r0.densfield(f, 0, 0, left, cells(left, f, 0));
        r0.end_of_frame(f, f, 1, kDigest);
        r1.densfield(f, 0, 0, right, cells(right, f, 1));
        r1.end_of_frame(f, f, 1, kDigest);
      } else {
        r0.densfield(f, 0, 0, low, cells(low, f, 0));
        r0.densfield(f, 0, 1, high, cells(high, f, 0));
        r0.end_of_frame(f, f, 2, kDigest);
        r1.end_of_frame(f, f, 0, kDigest);
      }
    }
    r0.bye(5, 5, 0);
    r1.bye(5, 5, 0);
    for (auto* c : {&r0, &r1})
      for (auto end = steady_clock::now() + seconds(30); steady_clock::now() < end;) {
        const auto h = c->receive(milliseconds(100));
        if (h && h->has_ack() && h->ack().bye()) break;
      }
  }
  t.join();
  ASSERT_EQ(rc, 0);
  ASSERT_EQ(server.counters().frames_written, 5u);
  // The newest frame's files are there; the old frame's include was not rewritten.
  ASSERT_TRUE(fs::exists(out / "dat/DensField0_4.inc"));
  const std::string inc0 = povstream::scene::read_file((out / "dat/DensField0_0.inc").string());
  EXPECT_NE(inc0.find("densfunction0process1"), std::string::npos) << inc0;
  const std::string inc4 = povstream::scene::read_file((out / "dat/DensField0_4.inc").string());
  EXPECT_EQ(inc4.find("densfunction0process1"), std::string::npos) << inc4;

  const double tolerance = 100.0 / 65535;  // a 2-byte voxel of 0..100, and some
  for (int f : {0, 4, 1}) {
    std::string log;
    const auto got = evaluate(out, f, &log);
    ASSERT_EQ(got.size(), std::size_t(kNx * kNy * kNz)) << "frame " << f << ": " << log;
    for (int k = 1; k <= kNz; ++k)
      for (int j = 1; j <= kNy; ++j)
        for (int i = 1; i <= kNx; ++i) {
          const int rank = f < 3 && i > 3 ? 1 : 0;  // frame f's layout
          EXPECT_NEAR(got[std::size_t(((k - 1) * kNy + (j - 1)) * kNx + (i - 1))], value(f, rank, i, j, k),
                      tolerance)
              << "frame " << f << " cell " << i << "," << j << "," << k;
        }
  }
  // A frame that was never written stops POV-Ray with a message naming it.
  std::string log;
  EXPECT_TRUE(evaluate(out, 5, &log).empty());
  EXPECT_NE(log.find("frame 5 is not available"), std::string::npos) << log;
  fs::remove_all(dir);
}
