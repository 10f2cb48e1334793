// Where POV-Ray puts a DensField's values for `interpolation 0|1|2`, in both layouts: the real server
// writes frames from raw ranks (wire_client.hpp) that ship what the adaptor ships (each block's part of
// the DensField box grown by the interpolation's halo), and the real POV-Ray evaluates the scene's own
// FIELD_<name><id> functions (#write to a file) and traces Listing 9's isosurface (trace()).
//
// Field: the linear f = a x + b y + c z + d of the cell centres (cell i centred at i - 0.5), 4 ranks in
// 2 x 2 blocks, two DensFields: 0 the whole domain (its faces are the domain's walls: the boundary cell is
// repeated), 1 an interior box (its faces have real neighbours) that crosses both rank borders.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <random>
#include <sstream>
#include <thread>

#include "povstream/scene/atomic_file.hpp"
#include "povstream/scene/df3.hpp"
#include "povstream/server/server.hpp"
#include "wire_client.hpp"

namespace fs = std::filesystem;
using namespace std::chrono;
using povstream::config::CellBox;
using povstream::server::test::box;
using povstream::server::test::WireClient;

namespace {

constexpr std::uint64_t kRun = 0x1e7e, kDigest = 0x1e7e5;

struct Vec {
  double x, y, z;  // waLBerla lattice coordinates
};
using Field = std::function<double(const Vec&)>;

struct RunSpec {
  std::string prm;
  std::array<int, 3> domain;
  std::vector<CellBox> blocks;   // one per rank
  std::vector<CellBox> shipped;  // per DensField: its box grown by the halo, clipped to the domain
  std::vector<Field> fields;     // per DensField
};

std::vector<double> sample(const CellBox& b, const Field& f) {
  std::vector<double> v;
  for (int k = b.lo[2]; k <= b.hi[2]; ++k)
    for (int j = b.lo[1]; j <= b.hi[1]; ++j)
      for (int i = b.lo[0]; i <= b.hi[0]; ++i) v.push_back(f({i - 0.5, j - 0.5, k - 0.5}));
  return v;
}

// Runs a real server on loopback for one frame (frame 0) sent by every rank; its output in `out`.
void serve_one_frame(const RunSpec& s, const fs::path& out) {
  povstream::server::ServeOptions o;
  o.listen = "tcp://127.0.0.1:*";
  o.out = out.string();
  o.exit_after_run = true;
  povstream::server::Server server(o);
  std::atomic<bool> stop{false};
  std::atomic<int> rc{-2};
  std::thread t([&] { rc = server.run(stop); });
  {
    std::vector<std::unique_ptr<WireClient>> ranks;
    const auto n = static_cast<std::uint32_t>(s.blocks.size());
    for (std::uint32_t r = 0; r < n; ++r) {
      ranks.push_back(std::make_unique<WireClient>(server.bound_endpoint(), r, kRun));
      ranks.back()->hello(n, kDigest);
    }
    ranks[0]->config(s.prm, s.domain, kDigest);
    for (std::uint32_t r = 0; r < n; ++r) {
      std::uint32_t sent = 0;
      for (std::size_t d = 0; d < s.shipped.size(); ++d) {
        const CellBox part = s.shipped[d].intersect(s.blocks[r]);
        if (part.empty()) continue;
        ranks[r]->densfield(0, std::uint32_t(d), 0, part, sample(part, s.fields[d]));
        ++sent;
      }
      ranks[r]->end_of_frame(0, 0, sent, kDigest);
      ranks[r]->bye(1, 1, 0);
    }
    for (auto& c : ranks)
      for (auto end = steady_clock::now() + seconds(60); steady_clock::now() < end;) {
        const auto h = c->receive(milliseconds(100));
        if (h && h->has_ack() && h->ack().bye()) break;
      }
  }
  t.join();
  ASSERT_EQ(rc, 0);
  ASSERT_EQ(server.counters().frames_written, 1u);
}

// Runs POV-Ray on `body` (after #include "Globals.inc", with the file handle `out` open on probe.txt)
// in the server's output directory and returns the numbers it wrote.
std::vector<double> povray_probe(const fs::path& out, const std::string& body, const std::string& declares,
                                 std::string* log) {
  std::ofstream(out / "probe.pov") << "#include \"Globals.inc\"\n"
                                      "#fopen out \"probe.txt\" write\n"
                                   << body
                                   << "#fclose out\n"
                                      "camera { location <0, 0, -10> look_at <0, 0, 0> }\n";
  fs::remove(out / "probe.txt");
  const std::string cmd = "cd '" + out.string() +
                          "' && '" POVRAY_EXECUTABLE "' -D +W8 +H8 Declare=timestep=0 " + declares +
                          " +Iprobe.pov +Oprobe.png > probe.log 2>&1 < /dev/null";
  const int status = std::system(cmd.c_str());
  *log = povstream::scene::read_file((out / "probe.log").string());
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || !fs::exists(out / "probe.txt")) return {};
  std::vector<double> v;
  std::ifstream in(out / "probe.txt");
  for (double x; in >> x;) v.push_back(x);
  return v;
}

// A POV-Ray number with every digit a double has.
std::string num(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

// The #write of FIELD_DENS<id> at a waLBerla point (POV-Ray <x, z, y>).
std::string probe_line(int id, const Vec& p) {
  return "#write (out, str(FIELD_DENS" + std::to_string(id) + "(" + num(p.x) + ", " + num(p.z) + ", " +
         num(p.y) + "), 0, 14), \"\\n\")\n";
}

// --- the linear field in a 10 x 8 x 7 domain -------------------------------------------------------------

constexpr std::array<int, 3> kDomain{10, 8, 7};
const CellBox kInterior = box({3, 3, 3}, {8, 6, 5});  // DensField 1; grown by 2 it still lies inside
constexpr double kLo = 0, kHi = 10;                   // range of both DensFields, precision 4

double linear(const Vec& p) {
  return 2 + 0.3 * p.x - 0.2 * p.y + 0.45 * p.z;
}

std::vector<CellBox> blocks_2x2() {
  std::vector<CellBox> b;
  for (int ry = 0; ry < 2; ++ry)
    for (int rx = 0; rx < 2; ++rx) b.push_back(box({1 + 5 * rx, 1 + 4 * ry, 1}, {5 + 5 * rx, 4 + 4 * ry, 7}));
  return b;
}

std::string linear_prm(const std::string& layout, int interpolation) {
  const std::string i = std::to_string(interpolation);
  return "povray {\n  layout " + layout +
         ";\n"
         "  DensField { field FIELD_DENS; range 0..10; precision 4; interpolation " +
         i +
         "; }\n"
         "  DensField { x L 3..8; y L 3..6; z L 3..5; field FIELD_DENS; range 0..10; precision 4; "
         "interpolation " +
         i +
         "; }\n"
         "  camera { position L <5,4,30>; lookAt L <5,4,1>; pointlight { position L <5,4,30>; } }\n"
         "}\n";
}

CellBox shipped(const CellBox& b, int halo) {
  return b.grown(halo).intersect(box({1, 1, 1}, kDomain));
}

// Coordinates along one axis of a box: both ends of [from, to], just inside them, the rank border at
// `border` and just beside it, and uniform ones.
std::vector<double> axis_points(double from, double to, double border, std::mt19937& rng, int uniform) {
  std::vector<double> v{from, from + 1e-3, from + 0.25, to - 0.25, to - 1e-3, to};
  if (border > from && border < to)
    for (double d : {-1e-3, 0.0, 1e-3, -0.5, 0.5}) v.push_back(border + d);
  std::uniform_real_distribution<double> u(from, to);
  for (int n = 0; n < uniform; ++n) v.push_back(u(rng));
  v.erase(std::remove_if(v.begin(), v.end(), [&](double x) { return x < from || x > to; }), v.end());
  return v;
}

// Points of [lo, hi] (per axis) that lie on each of its 6 faces, on the rank borders, and inside.
std::vector<Vec> box_points(const Vec& lo, const Vec& hi, std::uint32_t seed) {
  std::mt19937 rng(seed);
  const auto xs = axis_points(lo.x, hi.x, 5.0, rng, 4), ys = axis_points(lo.y, hi.y, 4.0, rng, 4),
             zs = axis_points(lo.z, hi.z, -1.0, rng, 3);
  std::vector<Vec> v;
  for (double x : xs)
    for (double y : ys)
      for (double z : zs) v.push_back({x, y, z});
  return v;
}

double clamp_axis(double v, double lo, double hi) {
  return std::min(std::max(v, lo), hi);
}

struct Errors {
  double centre = 0, linear = 0, wall = 0, outside = 0;
};

// Kept when a test fails, to read.
fs::path out_dir(const std::string& layout, int interpolation) {
  return fs::temp_directory_path() /
         ("povstream-interp-" + std::to_string(getpid()) + "-" + layout + std::to_string(interpolation));
}

// One layout and interpolation: the frame through the server, then FIELD_DENS0/1 evaluated by POV-Ray.
Errors evaluate_linear(const std::string& layout, int interpolation, const std::string& declares,
                       int scene_interpolation) {
  const fs::path out = out_dir(layout, interpolation);
  fs::remove_all(out);
  const CellBox whole = box({1, 1, 1}, kDomain);
  RunSpec s{linear_prm(layout, interpolation),
            kDomain,
            blocks_2x2(),
            {shipped(whole, interpolation), shipped(kInterior, interpolation)},
            {linear, linear}};
  serve_one_frame(s, out);
  if (::testing::Test::HasFatalFailure()) return {};

  struct Probe {
    int id;
    Vec p;
    double expect;
    double* worst;
  };
  Errors e;
  std::vector<Probe> probes;
  const CellBox dfs[2] = {whole, kInterior};
  for (int id = 0; id < 2; ++id) {
    const CellBox& b = dfs[id];
    const Vec first{b.lo[0] - 0.5, b.lo[1] - 0.5, b.lo[2] - 0.5},
        last{b.hi[0] - 0.5, b.hi[1] - 0.5, b.hi[2] - 0.5};
    // Every cell centre: the solver's value.
    for (int k = b.lo[2]; k <= b.hi[2]; ++k)
      for (int j = b.lo[1]; j <= b.hi[1]; ++j)
        for (int i = b.lo[0]; i <= b.hi[0]; ++i) {
          const Vec c{i - 0.5, j - 0.5, k - 0.5};
          probes.push_back({id, c, linear(c), &e.centre});
        }
    if (scene_interpolation == 0) {
      // Each cell's value fills the cell (points away from the cell faces).
      for (const Vec& p : box_points({b.lo[0] - 1.0, b.lo[1] - 1.0, b.lo[2] - 1.0},
                                     {double(b.hi[0]), double(b.hi[1]), double(b.hi[2])}, 7 + id)) {
        const Vec c{std::floor(p.x) + 0.5, std::floor(p.y) + 0.5, std::floor(p.z) + 0.5};
        if (std::fabs(p.x - std::round(p.x)) < 1e-6 || std::fabs(p.y - std::round(p.y)) < 1e-6 ||
            std::fabs(p.z - std::round(p.z)) < 1e-6 || p.x >= b.hi[0] || p.y >= b.hi[1] || p.z >= b.hi[2])
          continue;
        probes.push_back({id, p, linear(c), &e.linear});
      }
    } else if (id == 1 || scene_interpolation == 1) {
      // Linear between the first and the last cell centre, next to every face and across the rank
      // borders. DensField 0's tricubic reads past the walls' repeated cell within a cell of them.
      Vec lo = first, hi = last;
      if (id == 0 && scene_interpolation == 2)
        lo = {1.5, 1.5, 1.5}, hi = {last.x - 1, last.y - 1, last.z - 1};
      for (const Vec& p : box_points(lo, hi, 11 + id)) probes.push_back({id, p, linear(p), &e.linear});
      // Beyond the centres up to the box faces: DensField 1's halo holds real neighbours (still linear);
      // at DensField 0's walls trilinear holds the boundary cell's value.
      for (const Vec& p : box_points({b.lo[0] - 1.0, b.lo[1] - 1.0, b.lo[2] - 1.0},
                                     {b.hi[0] - 1e-6, b.hi[1] - 1e-6, b.hi[2] - 1e-6}, 13 + id)) {
        if (id == 1) {
          probes.push_back({id, p, linear(p), &e.wall});
        } else if (scene_interpolation == 1) {
          const Vec c{clamp_axis(p.x, first.x, last.x), clamp_axis(p.y, first.y, last.y),
                      clamp_axis(p.z, first.z, last.z)};
          probes.push_back({id, p, linear(c), &e.wall});
        }
      }
    }
  }
  // Outside DensField 1 its function is 0, i.e. FIELD_DENS1 = fmin: the halo is read, never shown.
  const CellBox& b = kInterior;
  for (const Vec& p : {Vec{b.lo[0] - 1.01, 4, 4}, Vec{b.hi[0] + 0.01, 4, 4}, Vec{5, b.lo[1] - 1.01, 4},
                       Vec{5, b.hi[1] + 0.01, 4}, Vec{5, 4, b.lo[2] - 1.01}, Vec{5, 4, double(b.hi[2])}})
    probes.push_back({1, p, kLo, &e.outside});

  std::string body;
  for (const auto& pr : probes) body += probe_line(pr.id, pr.p);
  std::string log;
  const auto got = povray_probe(out, body, declares, &log);
  EXPECT_EQ(got.size(), probes.size()) << log;
  if (got.size() != probes.size()) return {};
  for (std::size_t n = 0; n < probes.size(); ++n) {
    const double err = std::fabs(got[n] - probes[n].expect);
    // POVSTREAM_DEBUG_PROBES=1 names the points where the error grows past 1e-3 (to read a failure).
    if (err > *probes[n].worst && err > 1e-3 && std::getenv("POVSTREAM_DEBUG_PROBES"))
      std::printf("DF%d at %g,%g,%g: %.9g, expected %.9g\n", probes[n].id, probes[n].p.x, probes[n].p.y,
                  probes[n].p.z, got[n], probes[n].expect);
    *probes[n].worst = std::max(*probes[n].worst, err);
  }
  return e;
}

// The quantization bound of a 4-byte voxel of 0..10 written for `interpolation written` (2: fmax is the
// tricubic headroom's top code T, not 2^32-1, scene/df3.hpp), and what POV-Ray's arithmetic adds at the
// `scene` interpolation: trilinear interpolates in double (and #write prints 14 decimals), tricubic in
// float (2^-24 relative to the range, a few operations deep, times the decode factor (2^32-1)/T; its
// negative weights sum the quantization errors up to 1.25^3 times).
double quant_bound(double lo, double hi, int precision, int written) {
  return (hi - lo) / (2.0 * double(povstream::scene::df3_top_code(precision, written)));
}
double decode_gain(int precision, int written) {
  const auto f = povstream::scene::densfield_decode_factor(precision, written);
  return double(f.max_code) / double(f.top_code);
}
const double kDoubleArith = 1e-12;

double tolerance(int written, int scene) {
  const double q = quant_bound(kLo, kHi, 4, written);
  return scene == 2 ? 1.25 * 1.25 * 1.25 * q + 4 * decode_gain(4, written) * (kHi - kLo) / 16777216.0
                    : q + kDoubleArith;
}
double tolerance(int interpolation) {
  return tolerance(interpolation, interpolation);
}

class Interpolation : public ::testing::TestWithParam<std::tuple<std::string, int>> {};

TEST_P(Interpolation, LinearFieldAtCellCentresAndBetweenThem) {
  const auto [layout, mode] = GetParam();
  const Errors e = evaluate_linear(layout, mode, "", mode);
  if (HasFailure()) return;
  const double tol = tolerance(mode);
  RecordProperty("max_error_centre", num(e.centre));
  RecordProperty("max_error_between", num(e.linear));
  std::printf(
      "layout %s interpolation %d: max |error| centres %.3g, between %.3g, to the faces %.3g (tolerance "
      "%.3g)\n",
      layout.c_str(), mode, e.centre, e.linear, e.wall, tol);
  EXPECT_LE(e.centre, tol) << "at the cell centres";
  EXPECT_LE(e.linear, tol) << (mode == 0 ? "inside the cells" : "between the first and the last cell centre");
  EXPECT_LE(e.wall, tol) << "between the last cell centre and the box's faces";
  EXPECT_EQ(e.outside, 0.0) << "outside the DensField box";
  if (!HasFailure()) fs::remove_all(out_dir(layout, mode));
}

// The DensField was written for tricubic; a Declare lowering densfield<id>_interpolation to trilinear
// or none still puts the values at the right place.
TEST(InterpolationLowered, OnTheCommandLineValuesStayAtTheCellCentres) {
  for (const std::string layout : {"seamless", "patches"}) {
    for (int lower : {1, 0}) {
      const std::string d = "Declare=densfield0_interpolation=" + std::to_string(lower) +
                            " Declare=densfield1_interpolation=" + std::to_string(lower);
      const Errors e = evaluate_linear(layout, 2, d, lower);
      if (HasFailure()) return;
      EXPECT_LE(e.centre, tolerance(2, lower)) << layout << ", lowered to " << lower;
      EXPECT_LE(e.linear, tolerance(2, lower)) << layout << ", lowered to " << lower;
      EXPECT_EQ(e.outside, 0.0) << layout << ", lowered to " << lower;
    }
    if (!HasFailure()) fs::remove_all(out_dir(layout, 2));
  }
}

INSTANTIATE_TEST_SUITE_P(Modes, Interpolation,
                         ::testing::Combine(::testing::Values("seamless", "patches"),
                                            ::testing::Values(0, 1, 2)),
                         [](const auto& info) {
                           return std::get<0>(info.param) + "_interpolation" +
                                  std::to_string(std::get<1>(info.param));
                         });

// --- interpolation 2 where the field reaches the top of its range: the tricubic headroom ------------------

// A field of steep steps between fmin and fmax (range -1..1, like the report's shear layer), laid out so
// that tricubic overshoots most: per axis, cells 4n+2 and 4n+3 are "inner", 4n and 4n+1 "outer", and a
// cell is at fmax when an even number of its three axes are outer (the sign of Catmull-Rom's tensor
// weight at the point between cells 4n+2 and 4n+3 in every axis). The cells off the top carry a few
// different values near fmin, so that the cell centres test quantization too. Without the headroom,
// POV-Ray's tricubic value there passes the top code and comes back modulo 1 (near fmin): an error of
// about the range.
constexpr std::array<int, 3> kStepDomain{12, 12, 12};
constexpr double kStepLo = -1, kStepHi = 1;

double step_cell(int i, int j, int k) {
  auto outer = [](int c) { return (c % 4) < 2 ? 1 : 0; };
  if ((outer(i) + outer(j) + outer(k)) % 2 == 0) return kStepHi;
  return kStepLo + 0.01 * ((3 * i + 5 * j + 7 * k) % 10);
}
double step_field(const Vec& p) {
  return step_cell(int(std::lround(p.x + 0.5)), int(std::lround(p.y + 0.5)), int(std::lround(p.z + 0.5)));
}

// Catmull-Rom (POV-Ray's intp3) of the exact cell values at a point whose 4x4x4 neighbourhood of cell
// centres lies inside the domain, with POV-Ray's clamp of a pattern value below 0 (i.e. below fmin).
double step_tricubic(const Vec& p) {
  auto w = [](double t) {
    return std::array<double, 4>{(-t * t * t + 2 * t * t - t) / 2, (3 * t * t * t - 5 * t * t + 2) / 2,
                                 (-3 * t * t * t + 4 * t * t + t) / 2, (t * t * t - t * t) / 2};
  };
  // Cell c is centred at c - 0.5: u = p + 0.5 is the position in cell units, a the cell left of it.
  const double ux = p.x + 0.5, uy = p.y + 0.5, uz = p.z + 0.5;
  const int ax = int(std::floor(ux)), ay = int(std::floor(uy)), az = int(std::floor(uz));
  const auto wx = w(ux - ax), wy = w(uy - ay), wz = w(uz - az);
  double v = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k)
        v += wx[i] * wy[j] * wz[k] * (step_cell(ax - 1 + i, ay - 1 + j, az - 1 + k) - kStepLo);
  return kStepLo + std::max(v, 0.0);
}

class TricubicHeadroom : public ::testing::TestWithParam<std::tuple<std::string, int>> {};

TEST_P(TricubicHeadroom, StepsToTheTopOfTheRangeNeverWrap) {
  const auto [layout, precision] = GetParam();
  const fs::path out = fs::temp_directory_path() / ("povstream-headroom-" + std::to_string(getpid()) + "-" +
                                                    layout + std::to_string(precision));
  fs::remove_all(out);
  const CellBox whole = box({1, 1, 1}, kStepDomain);
  const std::string prm = "povray {\n  layout " + layout +
                          ";\n"
                          "  DensField { field FIELD_DENS; range -1..1; precision " +
                          std::to_string(precision) +
                          "; interpolation 2; }\n"
                          "  camera { position L <6,6,30>; lookAt L <6,6,6>; pointlight { position L "
                          "<6,6,30>; } }\n"
                          "}\n";
  // Two ranks split at x = 6|7.
  RunSpec s{
      prm, kStepDomain, {box({1, 1, 1}, {6, 12, 12}), box({7, 1, 1}, {12, 12, 12})}, {whole}, {step_field}};
  serve_one_frame(s, out);
  if (HasFatalFailure()) return;

  struct Probe {
    Vec p;
    double expect;
    bool centre;
  };
  std::vector<Probe> probes;
  for (int k = 1; k <= kStepDomain[2]; ++k)
    for (int j = 1; j <= kStepDomain[1]; ++j)
      for (int i = 1; i <= kStepDomain[0]; ++i)
        probes.push_back({{i - 0.5, j - 0.5, k - 0.5}, step_cell(i, j, k), true});
  // Between the centres where the neighbourhood is real cells (2..10 per axis): the worst points (between
  // cells 4n+2 and 4n+3 in every axis: 2, 6, 10) and uniform ones.
  for (double x : {2.0, 6.0, 10.0})
    for (double y : {2.0, 6.0, 10.0})
      for (double z : {2.0, 6.0, 10.0}) probes.push_back({{x, y, z}, step_tricubic({x, y, z}), false});
  std::mt19937 rng(17 + precision);
  std::uniform_real_distribution<double> u(2, 10);
  for (int n = 0; n < 400; ++n) {
    const Vec p{u(rng), u(rng), u(rng)};
    probes.push_back({p, step_tricubic(p), false});
  }
  std::string body;
  for (const auto& pr : probes) body += probe_line(0, pr.p);
  std::string log;
  const auto got = povray_probe(out, body, "", &log);
  ASSERT_EQ(got.size(), probes.size()) << log;

  // At the centres: the solver's value within the quantization bound of the headroom's top code, plus
  // POV-Ray's float arithmetic (2^-24 of the range a few operations deep, times the decode factor).
  // Between them: Catmull-Rom of the exact values within what the quantization errors add up to through
  // its weights (1.25^3) plus float arithmetic on values up to 189/128 of the range; a wrapped value
  // would be off by about the range.
  const double range = kStepHi - kStepLo;
  const double q = quant_bound(kStepLo, kStepHi, precision, 2);
  const double arith = 4 * decode_gain(precision, 2) * range / 16777216.0;
  const double tol_centre = q + arith, tol_between = 1.25 * 1.25 * 1.25 * q + 4 * arith;
  double worst_centre = 0, worst_between = 0, highest = -1e300, lowest = 1e300;
  for (std::size_t n = 0; n < probes.size(); ++n) {
    const double err = std::fabs(got[n] - probes[n].expect);
    if (err > (probes[n].centre ? tol_centre : tol_between) && std::getenv("POVSTREAM_DEBUG_PROBES"))
      std::printf("at %g,%g,%g: %.9g, expected %.9g\n", probes[n].p.x, probes[n].p.y, probes[n].p.z, got[n],
                  probes[n].expect);
    (probes[n].centre ? worst_centre : worst_between) =
        std::max(probes[n].centre ? worst_centre : worst_between, err);
    highest = std::max(highest, got[n]);
    lowest = std::min(lowest, got[n]);
  }
  std::printf(
      "layout %s precision %d: max |error| centres %.3g (tolerance %.3g), between %.3g (tolerance %.3g); "
      "values %.6g..%.6g of range -1..1\n",
      layout.c_str(), precision, worst_centre, tol_centre, worst_between, tol_between, lowest, highest);
  RecordProperty("max_error_centre", num(worst_centre));
  RecordProperty("max_error_between", num(worst_between));
  EXPECT_LE(worst_centre, tol_centre) << "at the cell centres";
  EXPECT_LE(worst_between, tol_between) << "between the cell centres (a wrap is an error of about the range)";
  // The probes do reach far into tricubic's overshoot above fmax (at most 189/128 - 1 of the range; the
  // cells off the top sit a little above fmin, which takes some of it), where a value without the
  // headroom would have wrapped; nothing is below fmin (POV-Ray clamps there).
  EXPECT_GT(highest, kStepHi + 0.4 * range) << "the overshoot was not probed";
  EXPECT_GE(lowest, kStepLo - tol_centre);
  if (!HasFailure()) fs::remove_all(out);
}

INSTANTIATE_TEST_SUITE_P(Precisions, TricubicHeadroom,
                         ::testing::Combine(::testing::Values("seamless", "patches"),
                                            ::testing::Values(1, 2, 4)),
                         [](const auto& info) {
                           return std::get<0>(info.param) + "_p" + std::to_string(std::get<1>(info.param));
                         });

// --- Listing 9's isosurface on a linear ramp ---------------------------------------------------------------

// The canal's DensFields (Listings 4 and 7) in a 50^3 domain; DensField 1 is a ramp through rho = 1.006
// on the plane through kP0 with gradient kG.
constexpr Vec kP0{24.3, 17.7, 26.2}, kG{0.00025, 0.0002, -0.0001};

double ramp(const Vec& p) {
  return 1.006 + kG.x * (p.x - kP0.x) + kG.y * (p.y - kP0.y) + kG.z * (p.z - kP0.z);
}

std::string canal_prm(const std::string& layout, int interpolation) {
  return "povray {\n  layout " + layout +
         ";\n"
         "  DensField { x L 0..'domainX'; y L 0..'domainY'; z L 25..25; field FIELD_VELOCITY; range "
         "0.0..0.017; "
         "precision 1; }\n"
         "  DensField { x L 10..'domainX'-10; y L 10..'domainY'/2; z L 0..'domainZ'; field FIELD_DENS; "
         "range 0.995..1.015; precision 4; interpolation " +
         std::to_string(interpolation) +
         "; }\n"
         "  camera { position L <25,25,100>; lookAt L <25,25,25>; pointlight { position L <25,25,100>; } }\n"
         "}\n";
}

class Isosurface : public ::testing::TestWithParam<std::tuple<std::string, int>> {};

TEST_P(Isosurface, Listing9SitsWhereTheRampCrossesItsThreshold) {
  const auto [layout, mode] = GetParam();
  const fs::path out = fs::temp_directory_path() /
                       ("povstream-iso-" + std::to_string(getpid()) + "-" + layout + std::to_string(mode));
  fs::remove_all(out);
  const std::array<int, 3> domain{50, 50, 50};
  const CellBox all = box({1, 1, 1}, domain);
  const CellBox slice = box({1, 1, 25}, {50, 50, 25}), dens = box({10, 10, 1}, {40, 25, 50});
  // Two ranks split at y = 17|18, inside the density box.
  RunSpec s{canal_prm(layout, mode),
            domain,
            {box({1, 1, 1}, {50, 17, 50}), box({1, 18, 1}, {50, 50, 50})},
            {slice, dens.grown(mode).intersect(all)},
            {[](const Vec&) { return 0.0; }, ramp}};
  serve_one_frame(s, out);
  if (HasFatalFailure()) return;

  // Rays from both sides of the plane, along its normal and obliquely, from points inside the density
  // box and Listing 9's contained_by box (POV-Ray x 11..39, y 1..49, z 11..39).
  const double g = std::sqrt(kG.x * kG.x + kG.y * kG.y + kG.z * kG.z);
  const Vec n{kG.x / g, kG.y / g, kG.z / g};
  std::string body = "#declare Iso =\n" + povstream::scene::read_file(ISOSURFACE_INC) + "\n";
  int rays = 0;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int a = -2; a <= 2; ++a)
    for (int b = -2; b <= 2; ++b)
      for (int side : {-1, 1}) {
        // On the plane: kP0 moved along two directions in it.
        const Vec t1{0.0, 0.1, 0.2}, t2{0.2, -0.25, 0.0};  // both orthogonal to kG
        const Vec q{kP0.x + 5 * a * t1.x + 5 * b * t2.x, kP0.y + 5 * a * t1.y + 5 * b * t2.y,
                    kP0.z + 5 * a * t1.z + 5 * b * t2.z};
        const Vec d{-side * n.x + 0.3 * u(rng), -side * n.y + 0.3 * u(rng), -side * n.z + 0.3 * u(rng)};
        const Vec start{q.x - 3 * d.x, q.y - 3 * d.y, q.z - 3 * d.z};
        body += "#declare N = <0,0,0>;\n#declare P = trace(Iso, <" + num(start.x) + ", " + num(start.z) +
                ", " + num(start.y) + ">, <" + num(d.x) + ", " + num(d.z) + ", " + num(d.y) +
                ">, N);\n"
                "#write (out, vlength(N), \" \", str(P.x,0,12), \" \", str(P.y,0,12), \" \", str(P.z,0,12), "
                "\"\\n\")\n";
        ++rays;
      }
  std::string log;
  const auto got = povray_probe(out, body, "", &log);
  ASSERT_EQ(got.size(), std::size_t(4 * rays)) << log;
  double worst = 0;
  for (int r = 0; r < rays; ++r) {
    ASSERT_GT(got[4 * r], 0.5) << "ray " << r << " missed the isosurface\n" << log;
    const Vec hit{got[4 * r + 1], got[4 * r + 3], got[4 * r + 2]};  // POV-Ray <x, z, y>
    ASSERT_TRUE(hit.x > 11 && hit.x < 39 && hit.y > 11 && hit.y < 25 && hit.z > 1 && hit.z < 49)
        << "ray " << r << " hit " << hit.x << "," << hit.y << "," << hit.z;
    worst = std::max(worst, std::fabs(ramp(hit) - 1.006) / g);  // distance from the plane, in cells
  }
  std::printf(
      "layout %s interpolation %d: %d rays, largest distance of a hit from the plane rho = 1.006: %.2e "
      "cell\n",
      layout.c_str(), mode, rays, worst);
  RecordProperty("max_distance_cells", num(worst));
  EXPECT_LE(worst, 0.01) << "cells between the isosurface and where the ramp crosses 1.006";
  fs::remove_all(out);
}

INSTANTIATE_TEST_SUITE_P(
    Modes, Isosurface, ::testing::Combine(::testing::Values("seamless", "patches"), ::testing::Values(1, 2)),
    [](const auto& info) {
      return std::get<0>(info.param) + "_interpolation" + std::to_string(std::get<1>(info.param));
    });

}  // namespace
