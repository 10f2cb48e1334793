// The VectorField stage through the real server (raw DEALER ranks, wire_client.hpp) and the real POV-Ray:
// the samples of every rank become one lattice, so the frame's include is the same bytes whether one rank
// or two sent them and a streamline crosses the rank border unbroken; POV-Ray finds the tubes and glyphs
// where the lines and samples are (trace()), in the colour of their speed (eval_pigment), and an old frame
// still renders its own lines after newer frames were written. Payloads that are no vector field are
// refused with a reason.
#include "povstream/server/stages/vectorfield_stage.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <regex>
#include <sstream>
#include <thread>

#include "povstream/server/server.hpp"
#include "povstream/test/files.hpp"
#include "povstream/test/temp_dir.hpp"
#include "wire_client.hpp"

namespace fs = std::filesystem;
using namespace std::chrono;
using povstream::config::CellBox;
using povstream::server::test::box;
using povstream::server::test::WireClient;

namespace {

constexpr std::uint64_t kRun = 0x7ec7, kDigest = 0x7ec70;
constexpr int kN = 16;  // the domain: 16 x 16 x 4 cells

// A field as a function of the cell's centre (solver frame, cell units).
using Field = std::function<std::array<double, 3>(double x, double y, double z)>;

// The payload of VectorField `item`'s samples `samples` (sample indices), float64.
void send_samples(WireClient& c, std::uint64_t frame, std::uint32_t item, std::uint32_t patch,
                  const CellBox& samples, int stride, const std::array<int, 3>& first_cell, const Field& f) {
  std::vector<double> v;
  for (int k = samples.lo[2]; k <= samples.hi[2]; ++k)
    for (int j = samples.lo[1]; j <= samples.hi[1]; ++j)
      for (int i = samples.lo[0]; i <= samples.hi[0]; ++i) {
        const double x = first_cell[0] + (i - 1) * stride - 0.5, y = first_cell[1] + (j - 1) * stride - 0.5,
                     z = first_cell[2] + (k - 1) * stride - 0.5;
        for (double c3 : f(x, y, z)) v.push_back(c3);
      }
  auto h = c.header();
  auto* p = h.mutable_payload();
  p->set_frame(frame);
  p->set_kind(povstream::wire::PAYLOAD_KIND_VECTORFIELD);
  p->set_item(item);
  p->set_patch(patch);
  p->set_encoding(povstream::wire::ENCODING_RAW);
  p->set_type(povstream::wire::VALUE_TYPE_FLOAT64);
  p->set_components(3);
  auto* b = p->mutable_box();
  b->set_xlo(samples.lo[0]), b->set_ylo(samples.lo[1]), b->set_zlo(samples.lo[2]);
  b->set_xhi(samples.hi[0]), b->set_yhi(samples.hi[1]), b->set_zhi(samples.hi[2]);
  c.send(h, v.data(), v.size() * sizeof(double));
}

struct ServedRun {
  std::unique_ptr<povstream::test::TempDir> dir;
  fs::path out;
  std::uint64_t frames_written = 0;
};

// A run of the real server with `ranks` raw ranks; `frames(clients)` sends every frame, its payloads and
// EndOfFrames.
ServedRun serve(const std::string& prm, int ranks,
                const std::function<void(std::vector<std::unique_ptr<WireClient>>&)>& frames) {
  auto dir = std::make_unique<povstream::test::TempDir>("povstream-vectorfield");
  povstream::server::ServeOptions o;
  o.listen = "tcp://127.0.0.1:*";
  o.out = *dir / "out";
  o.exit_after_run = true;
  povstream::server::Server server(o);
  std::atomic<bool> stop{false};
  std::atomic<int> rc{-2};
  std::thread t([&] { rc = server.run(stop); });
  {
    std::vector<std::unique_ptr<WireClient>> c;
    for (int r = 0; r < ranks; ++r) {
      c.push_back(std::make_unique<WireClient>(server.bound_endpoint(), r, kRun));
      c.back()->hello(ranks, kDigest);
    }
    c[0]->config(prm, {kN, kN, 4}, kDigest);
    frames(c);
    for (auto& r : c) r->bye(1, 1, 0);
    for (auto& r : c)
      for (auto end = steady_clock::now() + seconds(60); steady_clock::now() < end;) {
        const auto h = r->receive(milliseconds(100));
        if (h && h->has_ack() && h->ack().bye()) break;
      }
  }
  t.join();
  EXPECT_EQ(rc, 0);
  const fs::path out = dir->path() / "out";
  return {std::move(dir), out, server.counters().frames_written};
}

std::string read(const fs::path& p) {
  return fs::exists(p) ? povstream::test::slurp(p) : std::string();
}

// Runs POV-Ray on `probe` (SDL after #include "Globals.inc") in `out` at frame `timestep`; returns the
// lines it #wrote to probe.txt, "" if it failed (then *log has its output).
// `prelude` comes before Globals.inc (what a resource would declare), after probe_out is opened.
std::string povray(const fs::path& out, int timestep, const std::string& probe, std::string* log,
                   const std::string& prelude = "") {
  std::ofstream(out / "probe.pov") << "#fopen probe_out \"probe.txt\" write\n"
                                   << prelude << "#include \"Globals.inc\"\n#include \"functions.inc\"\n"
                                   << probe << "#fclose probe_out\n"
                                   << "camera { location <8, 40, 8> look_at <8, 0, 8> }\n";
  fs::remove(out / "probe.txt");
  const std::string cmd =
      "cd '" + out.string() +
      "' && '" POVRAY_EXECUTABLE "' -D +W8 +H8 Declare=timestep=" + std::to_string(timestep) +
      " +Iprobe.pov +Oprobe.png > probe.log 2>&1 < /dev/null";
  const int status = std::system(cmd.c_str());
  *log = read(out / "probe.log");
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) return "";
  return read(out / "probe.txt");
}

// Every point of every sphere_sweep in an include, as the solver frame's (x, y, z).
std::vector<std::array<double, 3>> sweep_points(const std::string& inc) {
  std::vector<std::array<double, 3>> pts;
  const std::regex point(R"(<([-0-9.e]+), ([-0-9.e]+), ([-0-9.e]+)>, [0-9.]+)");
  std::istringstream lines(inc);
  for (std::string line; std::getline(lines, line);) {
    if (line.find("sphere_sweep") == std::string::npos) continue;
    for (std::sregex_iterator m(line.begin(), line.end(), point), end; m != end; ++m)
      pts.push_back({std::stod((*m)[1]), std::stod((*m)[3]), std::stod((*m)[2])});  // POV <x, z, y>
  }
  return pts;
}

// Solid-body rotation about the domain's centre axis, in the z plane: |u| = 0.001 r.
std::array<double, 3> rotation(double x, double y, double) {
  return {-0.001 * (y - 8), 0.001 * (x - 8), 0};
}

const char* kRotationPrm = R"(
povray {
  VectorField {
    field FIELD_VELOCITY; z L 1..1; range 0..0.008;
    streamlines { line { from L <9,8,0.5>; to L <14,8,0.5>; count 4; } step 0.25; radius 0.2; }
  }
}
)";

TEST(VectorFieldStage, OneLatticeFromEveryRankTheSameBytesForOneRankOrTwo) {
  const CellBox all = box({1, 1, 1}, {16, 16, 1});
  const ServedRun one = serve(kRotationPrm, 1, [&](auto& c) {
    send_samples(*c[0], 0, 0, 0, all, 1, {1, 1, 1}, rotation);
    c[0]->end_of_frame(0, 0, 1, kDigest);
  });
  // Two ranks split at x = 8 | 9 (the lines circle the centre, so each crosses the border twice).
  const ServedRun two = serve(kRotationPrm, 2, [&](auto& c) {
    send_samples(*c[0], 0, 0, 0, box({1, 1, 1}, {8, 16, 1}), 1, {1, 1, 1}, rotation);
    send_samples(*c[1], 0, 0, 0, box({9, 1, 1}, {16, 16, 1}), 1, {1, 1, 1}, rotation);
    c[0]->end_of_frame(0, 0, 1, kDigest);
    c[1]->end_of_frame(0, 0, 1, kDigest);
  });
  ASSERT_EQ(one.frames_written, 1u);
  ASSERT_EQ(two.frames_written, 1u);
  const std::string a = read(one.out / "dat/VectorField0_0.inc"),
                    b = read(two.out / "dat/VectorField0_0.inc");
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(a, b);
  EXPECT_NE(a.find("vectorfield0_lines = 4;"), std::string::npos) << a;
  // The lines are circles about (8, 8): every point at its seed's radius (RK4 and linear interpolation of a
  // linear field: exact but for the step's error), on both sides of the border x = 8.
  const auto pts = sweep_points(a);
  ASSERT_GT(pts.size(), 100u);
  std::size_t left = 0, right = 0;
  for (const auto& p : pts) {
    const double r = std::hypot(p[0] - 8, p[1] - 8);
    const double nearest = std::round((r - 1) / (5.0 / 3)) * (5.0 / 3) + 1;  // seeds at r = 1, 2.67, 4.33, 6
    EXPECT_NEAR(r, nearest, 1e-3) << p[0] << "," << p[1];
    EXPECT_DOUBLE_EQ(p[2], 0.5);
    (p[0] < 8 ? left : right)++;
  }
  EXPECT_GT(left, 20u);
  EXPECT_GT(right, 20u);
}

// Uniform flow along +y (frame 0) or +x (frame 1) at 0.006 in the plane z = 1; VectorField 1 shows the same
// field as glyphs every 4 cells in the plane z = 4.
std::array<double, 3> along_y(double, double, double) {
  return {0, 0.006, 0};
}
std::array<double, 3> along_x(double, double, double) {
  return {0.006, 0, 0};
}

const char* kUniformPrm = R"(
povray {
  VectorField {
    field FIELD_VELOCITY; z L 1..1; range 0..0.008;
    streamlines { line { from L <2.5,8,0.5>; to L <13.5,8,0.5>; count 3; } radius 0.3; }
  }
  VectorField { field FIELD_VELOCITY; z L 4..4; stride 4; range 0..0.008; glyphs { scale 500; radius 0.4; } }
}
)";

TEST(VectorFieldStage, PovRayFindsTubesAndGlyphsWhereTheyAreInTheirSpeedsColour) {
  const ServedRun run = serve(kUniformPrm, 1, [&](auto& c) {
    for (int f = 0; f < 2; ++f) {
      const auto& field = f == 0 ? Field(along_y) : Field(along_x);
      send_samples(*c[0], f, 0, 0, box({1, 1, 1}, {16, 16, 1}), 1, {1, 1, 1}, field);
      send_samples(*c[0], f, 1, 0, box({1, 1, 1}, {4, 4, 1}), 4, {1, 1, 4}, field);
      c[0]->end_of_frame(f, f, 2, kDigest);
    }
  });
  ASSERT_EQ(run.frames_written, 2u);
  // Frame 0, rendered after frame 1 was written: straight lines along y at x = 2.5, 8, 13.5 (seeds), from
  // the box's face y = 0.5 to y = 15.5. A ray straight down (POV-Ray -y is the solver's -z) onto each line
  // hits the tube's top, 0.3 above its axis at z = 0.5; between the lines it misses.
  std::ostringstream probe;
  probe
      << "#macro Down(X, Y) trace(vectorfield0, <X, 10, Y>, -y, N) #end\n"
         "#declare N = <0, 0, 0>;\n"
         "#for (I, 0, 2) #for (Y, 2, 14, 4)\n"
         "  #local X = 2.5 + 5.5 * I; #local H = Down(X, Y);\n"
         "  #write (probe_out, \"line \", vstr(3, H, \" \", 0, 6), \" \", vstr(3, N, \" \", 0, 6), \"\\n\")\n"
         "#end #end\n"
         "#local H = Down(5.25, 8);\n"
         "#write (probe_out, \"between \", vstr(3, N, \" \", 0, 6), \"\\n\")\n"
         // The tubes' colour: the look at the speed's fraction 0.006 / 0.008 = 0.75 is viridis's fourth stop.
         "#local P = vectorfield0_pigment(0.75);\n"
         "#write (probe_out, \"colour \", vstr(3, eval_pigment(P, <0,0,0>), \" \", 0, 6), \"\\n\")\n"
         // A glyph sits at every 4th cell of the plane z = 4 (its centre 3.5 up), along y.
         "#local G = trace(vectorfield1, <4.5, 10, 4.5>, -y, N);\n"
         "#write (probe_out, \"glyph \", vstr(3, G, \" \", 0, 6), \"\\n\")\n";
  std::string log;
  const std::string got = povray(run.out, 0, probe.str() + "", &log);
  ASSERT_FALSE(got.empty()) << log;
  std::istringstream in(got);
  int hits = 0;
  for (std::string tag; in >> tag;) {
    if (tag == "line") {
      double hx, hy, hz, nx, ny, nz;
      in >> hx >> hy >> hz >> nx >> ny >> nz;
      EXPECT_NEAR(hy, 0.5 + 0.3, 1e-4) << got;  // POV-Ray y: the solver's z
      EXPECT_NEAR(ny, 1, 1e-3) << got;          // the tube's top faces up
      ++hits;
    } else if (tag == "between") {
      double nx, ny, nz;
      in >> nx >> ny >> nz;
      EXPECT_EQ(nx * nx + ny * ny + nz * nz, 0) << "a tube between the lines:\n" << got;
    } else if (tag == "colour") {
      double r, g, b;
      in >> r >> g >> b;
      // The map's sRGB values, which POV-Ray keeps as linear light.
      auto linear = [](double c) { return std::pow((c + 0.055) / 1.055, 2.4); };
      EXPECT_NEAR(r, linear(0.369), 1e-3);
      EXPECT_NEAR(g, linear(0.789), 1e-3);
      EXPECT_NEAR(b, linear(0.383), 1e-3);
    } else if (tag == "glyph") {
      double x, y, z;
      in >> x >> y >> z;
      // The glyph at cell (5, 5, 4), centre (4.5, 4.5, 3.5): a cone along y, 500 * 0.006 = 3 cells long,
      // radius 0.4 at its base; straight down through its axis the ray meets the cone's surface at most
      // 0.4 above the axis.
      EXPECT_GT(y, 3.5);
      EXPECT_LE(y, 3.9 + 1e-6);
    }
  }
  EXPECT_EQ(hits, 12) << got;
  // Frame 1 flows along x: its lines stop at the box at once (their seeds' y = 8 is the line they follow,
  // x from the seed to the faces), so the ray at (8, 12) finds no tube there, unlike frame 0's.
  const std::string late =
      povray(run.out, 1,
             "#declare N = <0,0,0>; #local H = trace(vectorfield0, <8, 10, 12>, -y, N);\n"
             "#write (probe_out, vstr(3, N, \" \", 0, 6), \"\\n\")\n",
             &log);
  ASSERT_FALSE(late.empty()) << log;
  EXPECT_EQ(late, "0.000000 0.000000 0.000000\n");
  const std::string inc1 = read(run.out / "dat/VectorField0_1.inc");
  EXPECT_NE(inc1.find("ends: box and box"), std::string::npos) << inc1;
}

const char* kVisTypePrm = R"(
povray {
  VectorField { field FIELD_VELOCITY; z L 4..4; stride 4; range 0..0.008; povvistype 2; glyphs { scale 500; } }
  PovVisType { id 2; macro GlyphLook; no_shadow; }
}
)";

TEST(VectorFieldStage, APovVisTypesMacroGetsTheSpeedAsAFunction) {
  const ServedRun run = serve(kVisTypePrm, 1, [&](auto& c) {
    send_samples(*c[0], 0, 0, 0, box({1, 1, 1}, {4, 4, 1}), 4, {1, 1, 4}, along_y);
    c[0]->end_of_frame(0, 0, 1, kDigest);
  });
  ASSERT_EQ(run.frames_written, 1u);
  // The macro, as a user's resource would define it, sees each glyph's speed fraction: 0.006 / 0.008.
  const std::string prelude =
      "#macro GlyphLook(F)\n"
      "  #write (probe_out, \"glyph \", str(F(0, 0, 0), 0, 4), \"\\n\")\n"
      "  pigment { function { F(x, y, z) } color_map { [0 rgb 0] [1 rgb <1, 0, 0>] } }\n"
      "#end\n";
  std::string log;
  const std::string got =
      povray(run.out, 0,
             "#declare N = <0, 0, 0>; #local G = trace(vectorfield0, <4.5, 10, 4.5>, -y, N);\n"
             "#write (probe_out, \"hit \", vstr(3, N, \" \", 0, 3), \"\\n\")\n",
             &log, prelude);
  ASSERT_FALSE(got.empty()) << log;
  std::string expected;
  for (int i = 0; i < 16; ++i) expected += "glyph 0.7500\n";
  EXPECT_EQ(got.substr(0, expected.size()), expected) << got;
  EXPECT_NE(got.find("hit "), std::string::npos) << got;
  EXPECT_EQ(got.find("hit 0.000 0.000 0.000"), std::string::npos) << "no glyph where one stands:\n" << got;
}

// A frame's VectorField payloads as ingest leaves them, float64 unless told otherwise.
povstream::server::Payload payload(
    int item, const CellBox& samples, int components,
    povstream::server::ValueType type = povstream::server::ValueType::Float64) {
  povstream::server::Payload p;
  p.kind = povstream::server::PayloadKind::VectorField;
  p.item = item;
  p.box = samples;
  p.components = components;
  p.type = type;
  const std::size_t bytes =
      static_cast<std::size_t>(samples.cells()) * components * povstream::server::value_size(type);
  p.bulk = std::make_shared<zmq::message_t>(bytes);
  std::memset(p.bulk->data(), 0, bytes);
  return p;
}

TEST(VectorFieldStage, RefusesWhatIsNoVectorFieldAndSaysWhatIsMissing) {
  const auto run = povstream::server::make_run_config(1, 2, "t.prm", kRotationPrm, {kN, kN, 4}, 1, {});
  povstream::server::CompleteFrame frame;
  auto& ps = frame.payloads[povstream::server::PayloadKind::VectorField];
  ps.push_back(payload(0, box({1, 1, 1}, {8, 16, 1}), 3));  // half the lattice, valid
  ps.push_back(payload(0, box({9, 1, 1}, {16, 16, 1}), 1));
  ps.push_back(payload(0, box({9, 1, 1}, {16, 16, 1}), 3, povstream::server::ValueType::UInt16));
  std::vector<std::string> problems;
  const auto grid = povstream::server::stages::assemble_vectorfield(*run, frame, 0, problems);
  EXPECT_EQ(grid.n, (std::array<int, 3>{16, 16, 1}));
  ASSERT_EQ(problems.size(), 3u);
  EXPECT_EQ(
      problems[0],
      "rank 0 sent VectorField 0 with 1 components per sample: a VectorField has 3 components per sample "
      "of its lattice");
  EXPECT_EQ(problems[1], "rank 0 sent VectorField 0 as uint16 values: a VectorField is floating point");
  EXPECT_EQ(problems[2], "VectorField 0: 128 of 256 samples arrived (the rest are 0: walls)");
}

}  // namespace
