// The overlay as POV-Ray draws it: a DensField's legend shows the look of its slice at the values of its
// scale, its labels are there, it stays beside the domain, and the stamp says the frame's step and time.
// Renders of a complete output directory (Globals.inc, Cam0.pov, df3 files) by the real POV-Ray 3.7.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "configs.hpp"
#include "povstream/scene/atomic_file.hpp"
#include "povstream/scene/df3.hpp"
#include "povstream/scene/scene_writer.hpp"
#include "support.hpp"

namespace povstream::scene {
namespace {

using test::Image;
using test::TempDir;

constexpr int kW = 320, kH = 240;
// Straight above the slice z = 25 of a 50^3 domain; a field of view that leaves room beside the domain.
constexpr double kCamHeight = 120, kAngle = 70, kPlane = 24.5;

config::Camera top_camera() {
  config::Camera cam;
  cam.position = {25, 25, kCamHeight};
  cam.look_at = {25, 25, kPlane};
  cam.sky = config::Vec3{0, 1, 0};
  cam.angle = kAngle;
  return cam;
}

// Where the camera shows the point (x, y, z) of the lattice: (column, row) in pixels, rows from the top.
std::pair<double, double> project(double x, double y, double z) {
  const double t = std::tan(kAngle / 2 * M_PI / 180);
  const double depth = kCamHeight - z;
  const double sx = ((x - 25) / depth / t + 1) / 2;
  const double sy = ((y - 25) / depth / (t * kH / kW) + 1) / 2;
  return {sx * kW, (1 - sy) * kH};
}

// The slice's field as a fraction of its range: plateaus at 0 (x < 10), 1/2 (20..30) and 1 (x > 40).
double fraction(double x) {
  if (x < 10) return 0;
  if (x < 20) return (x - 10) / 20;
  if (x < 30) return 0.5;
  if (x < 40) return 0.5 + (x - 30) / 20;
  return 1;
}

// Listing 4 (the media look of Listing 5) with a legend, and the stamp of frame 0 (step 250, dt 1e-4).
config::PovrayConfig media_config() {
  auto cfg = test::listing4_config(config::Layout::Seamless);
  cfg.domain = {50, 50, 50};
  cfg.densfields[0].legend = true;
  cfg.densfields[0].unit = "m/s";
  cfg.cameras.push_back(top_camera());
  cfg.dt = 1e-4;
  return cfg;
}

void write_scene(const TempDir& dir, const config::PovrayConfig& cfg) {
  write_text_atomic(dir.path(), globals_inc_path(), globals_inc(cfg));
  write_text_atomic(dir.path(), camera_path(0), camera_pov(cfg, cfg.cameras[0]));
  write_text_atomic(dir.path(), resource_path(0), test::fixture("blended-density.inc"));
  write_text_atomic(dir.path(), frame_inc_path(0), frame_inc(0, 250));
  const auto& df = cfg.densfields[0];
  std::vector<float> v;
  for (int y = df.box.lo[1]; y <= df.box.hi[1]; ++y)
    for (int x = df.box.lo[0]; x <= df.box.hi[0]; ++x)
      v.push_back(float(df.range_lo + fraction(x - 0.5) * (df.range_hi - df.range_lo)));
  const Quantizer q(df.range_lo, df.range_hi, df.precision);
  std::vector<std::uint8_t> vox(v.size());
  q.run(v.data(), ValueType::Float32, v.size(), vox.data());
  write_df3(dir / df3_path_seamless(0, 0), df.box.size(), df.precision, vox.data());
  write_text_atomic(dir.path(), densfield_inc_path_seamless(0), densfield_inc_seamless(df));
}

Image render(const TempDir& dir, const std::string& extra, const std::string& out) {
  const auto run = test::run_povray(dir.path(), "+W" + std::to_string(kW) + " +H" + std::to_string(kH) +
                                                    " +FP Declare=timestep=0 " + extra + " +ICam0.pov +O" + out);
  EXPECT_EQ(run.exit_code, 0) << run.log;
  return test::read_ppm(dir / out);
}

// The legend's bar in slot 0 on the right (docs/SCENE.md): 0.02 h from the slot's edge, 0.035 h wide, from
// 20 % to 80 % of the height; the values' text starts 0.024 h right of it.
struct Bar {
  double x0, x1, top, bottom;  // pixels
};
Bar bar() {
  const double h = kH, aspect = double(kW) / kH;
  const double slot = 1 - (0.02 + 0.24) / aspect;
  const double x0 = (slot + 0.02 / aspect) * kW;
  return {x0, x0 + 0.035 / aspect * kW, 0.2 * h, 0.8 * h};
}

double distance(const Image::Pixel& a, const Image::Pixel& b) {
  return std::max({std::fabs(a.r - b.r), std::fabs(a.g - b.g), std::fabs(a.b - b.b)});
}

// The legend's colours at 0, 1/2 and 1 of its length are the slice's where the field has those values.
void expect_legend_matches_the_slice(const Image& img) {
  const Bar b = bar();
  const int col = int(std::lround((b.x0 + b.x1) / 2));
  for (double q : {0.0, 0.5, 1.0}) {
    // The slice where the field is q (a plateau's middle), and the bar's row at q of its length (half a
    // pixel inside its ends).
    const double x = q == 0 ? 5 : q == 0.5 ? 25 : 45;
    const auto [c, r] = project(x - 0.5, 25, kPlane);
    const auto slice = img.mean(int(c), int(r));
    // The bar's pixel row nearest q of its length; the colour may differ from q's by the ramp's change
    // over that pixel (steep at the colour map's ends: the picture is gamma-encoded).
    const int row = std::clamp(int(b.bottom - q * (b.bottom - b.top)), int(b.top), int(b.bottom) - 1);
    const int inward = q == 1 ? row + 1 : row - 1;
    const auto legend = img.mean(col, row, 0);
    const double pixel = distance(legend, img.mean(col, inward, 0));
    EXPECT_LT(distance(slice, legend), 8 + pixel)
        << "q " << q << ": slice " << slice.r << "," << slice.g << "," << slice.b << " legend " << legend.r
        << "," << legend.g << "," << legend.b;
  }
}

TEST(Legend, MediaLookShowsTheSlicesColoursAtItsValues) {
  TempDir dir;
  write_scene(dir, media_config());
  const Image img = render(dir, "", "on.ppm");
  expect_legend_matches_the_slice(img);
  // The colour map runs from transparent over green (1/2) to red (1): the bar shows it, not a flat fill.
  const Bar b = bar();
  const int col = int(std::lround((b.x0 + b.x1) / 2));
  const auto mid = img.mean(col, int(std::lround((b.top + b.bottom) / 2)));
  EXPECT_GT(mid.g, 100);
  EXPECT_GT(img.mean(col, int(b.top) + 2).r, 150);
}

// The sphere demo's pigment look (solver-mini/cases/PigmentLook.inc) on the slice's top face, which the
// camera sees: the face carries its cells' values (POV-Ray's pattern alone reads 0 there), and the legend
// shows the same colours.
TEST(Legend, PigmentLookShowsTheSlicesColoursAtItsValues) {
  TempDir dir;
  auto cfg = media_config();
  cfg.vistypes[5] = config::VisType{};
  cfg.vistypes[5].id = 5;
  cfg.vistypes[5].macro = "ViridisPigment";
  write_scene(dir, cfg);
  test::write_bytes(dir / resource_path(0), test::fixture("blended-density.inc") + "\n" +
                                                test::read_bytes(std::string(POVSTREAM_DEMO_CASES) +
                                                                 "/PigmentLook.inc"));
  const Image img = render(dir, "", "on.ppm");
  expect_legend_matches_the_slice(img);
  // viridis: violet at 0, yellow at 1 (the top face, not the map's 0 everywhere).
  const auto [c1, r1] = project(44.5, 25, kPlane);
  const auto top = img.mean(int(c1), int(r1));
  EXPECT_GT(top.r, 200) << top.r << "," << top.g << "," << top.b;
  EXPECT_LT(top.b, 100) << top.r << "," << top.g << "," << top.b;
  // Every pixel of the face shows a value of the map, none the background: no speckles on the face.
  int speckles = 0;
  const auto [a0, b0] = project(1, 49, kPlane);
  const auto [a1, b1] = project(49, 1, kPlane);
  for (int r = int(b0) + 1; r < int(b1); ++r)
    for (int c = int(a0) + 1; c < int(a1); ++c) {
      const auto p = img.mean(c, r, 0);
      if (p.r + p.g + p.b < 60) ++speckles;
    }
  EXPECT_EQ(speckles, 0);
}

TEST(Legend, LabelsAndStampAreDrawnBesideTheDomainAndGoWithTheirSwitches) {
  TempDir dir;
  write_scene(dir, media_config());
  const Image on = render(dir, "", "on.ppm");
  const Image off = render(dir, "Declare=povstream_legends=0 Declare=povstream_stamp=0", "off.ppm");
  const Image legend_only = render(dir, "Declare=povstream_stamp=0", "legend.ppm");
  // The domain's projection: the box of its corners' pixels (its top face is the widest, nearest).
  double c0 = kW, c1 = 0, r0 = kH, r1 = 0;
  for (double x : {0.0, 50.0})
    for (double y : {0.0, 50.0})
      for (double z : {0.0, 50.0}) {
        const auto [c, r] = project(x, y, z);
        c0 = std::min(c0, c), c1 = std::max(c1, c), r0 = std::min(r0, r), r1 = std::max(r1, r);
      }
  const Bar b = bar();
  int overlay = 0, labels = 0, stamp = 0, inside = 0;
  for (int r = 0; r < kH; ++r)
    for (int c = 0; c < kW; ++c) {
      const auto p = on.mean(c, r, 0), q = off.mean(c, r, 0), l = legend_only.mean(c, r, 0);
      if (distance(p, q) <= 8) continue;
      ++overlay;
      if (c >= c0 - 1 && c <= c1 + 1 && r >= r0 - 1 && r <= r1 + 1) ++inside;
      const bool white = std::min({p.r, p.g, p.b}) > 150;
      if (white && c > b.x1 + 2 && r >= b.top - 10 && r <= b.bottom + 10) ++labels;
      if (white && distance(l, q) <= 8) ++stamp;  // there without the legends, gone without the stamp
    }
  EXPECT_GT(overlay, 1000);
  EXPECT_EQ(inside, 0) << "overlay pixels over the domain's projection";
  EXPECT_GT(labels, 60) << "no value labels beside the bar";
  EXPECT_GT(stamp, 40) << "no stamp";
}

// The stamp's text as POV-Ray composes it: the step of dat/Frame_<frame>.inc and t = step * dt; without
// that file, the frame number.
TEST(Legend, StampSaysTheStepAndTheTime) {
  TempDir dir;
  write_scene(dir, media_config());
  const std::string probe =
      "#include \"Cam0.pov\"\n"
      "#fopen Out \"stamp.txt\" write\n"
      "#write (Out, povstream_stamp_text, \"\\n\")\n"
      "#fclose Out\n";
  test::write_bytes(dir / "probe.pov", probe);
  auto run = test::run_povray(dir.path(), "+W64 +H48 -F Declare=timestep=0 +Iprobe.pov");
  ASSERT_EQ(run.exit_code, 0) << run.log;
  EXPECT_EQ(test::read_bytes(dir / "stamp.txt"), "step 250    t = 0.025 s\n");
  std::remove((dir / frame_inc_path(0)).c_str());
  run = test::run_povray(dir.path(), "+W64 +H48 -F Declare=timestep=0 +Iprobe.pov");
  ASSERT_EQ(run.exit_code, 0) << run.log;
  EXPECT_EQ(test::read_bytes(dir / "stamp.txt"), "frame 0\n");
}

// The labels are the range's ends and middle, with as many decimals as they have (within two more than
// the range needs) and no trailing zeros.
TEST(Legend, LabelsSayTheRangesValues) {
  auto cfg = media_config();
  auto label_line = [&](double lo, double hi) {
    cfg.densfields[0].range_lo = lo, cfg.densfields[0].range_hi = hi;
    const std::string g = globals_inc(cfg);
    const auto at = g.find("povstream_ov_labels(Slot, \"");
    return g.substr(at, g.find('\n', at) - at);
  };
  EXPECT_EQ(label_line(0, 0.017), "povstream_ov_labels(Slot, \"|u| (m/s)\", \"0\", \"0.0085\", \"0.017\")");
  EXPECT_EQ(label_line(0, 0.035), "povstream_ov_labels(Slot, \"|u| (m/s)\", \"0\", \"0.0175\", \"0.035\")");
  EXPECT_EQ(label_line(0.995, 1.015),
            "povstream_ov_labels(Slot, \"|u| (m/s)\", \"0.995\", \"1.005\", \"1.015\")");
  EXPECT_EQ(label_line(0, 1.0 / 3), "povstream_ov_labels(Slot, \"|u| (m/s)\", \"0\", \"0.1667\", \"0.3333\")");
  EXPECT_EQ(label_line(-5000, 5000), "povstream_ov_labels(Slot, \"|u| (m/s)\", \"-5000\", \"0\", \"5000\")");
}

// An isosurface's look (a PovVisType without a macro: Listing 7's transparent box) has no legend.
TEST(Legend, NoLegendWithoutAColourMap) {
  TempDir dir;
  auto cfg = media_config();
  cfg.densfields[0].legend = false;
  write_scene(dir, cfg);
  EXPECT_EQ(globals_inc(cfg).find("#macro povstream_legend0"), std::string::npos);
  const Image on = render(dir, "Declare=povstream_stamp=0", "on.ppm");
  const Image off = render(dir, "Declare=povstream_legends=0 Declare=povstream_stamp=0", "off.ppm");
  ASSERT_EQ(on.rgb, off.rgb);
}

}  // namespace
}  // namespace povstream::scene
