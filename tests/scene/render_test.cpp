// Complete output directories rendered by the real POV-Ray 3.7: Globals.inc, Cam0.pov, the tests' own
// resources (fixtures/: the colour-mapped media macro, the isosurface, the free-surface material) and df3
// files written with the writer for synthetic fields. Renders are small (160x120) PPM images that the
// tests decode and look at.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <regex>

#include "configs.hpp"
#include "povstream/config/parameter_file.hpp"
#include "povstream/scene/atomic_file.hpp"
#include "povstream/scene/df3.hpp"
#include "povstream/scene/scene_writer.hpp"
#include "support.hpp"

namespace povstream::scene {
namespace {

using test::Image;
using test::TempDir;

constexpr int kW = 160, kH = 120;

// A field value at a cell centre (x, y, z are lattice coordinates: cell i is centred at i - 0.5).
using FieldFn = std::function<double(double, double, double)>;

std::vector<float> sample(const config::CellBox& b, const FieldFn& f) {
  std::vector<float> v;
  v.reserve(std::size_t(b.cells()));
  for (int z = b.lo[2]; z <= b.hi[2]; ++z)
    for (int y = b.lo[1]; y <= b.hi[1]; ++y)
      for (int x = b.lo[0]; x <= b.hi[0]; ++x) v.push_back(float(f(x - 0.5, y - 0.5, z - 0.5)));
  return v;
}

void write_df3_of(const std::string& path, const config::DensFieldSpec& df, const config::CellBox& b,
                  const FieldFn& f) {
  const auto v = sample(b, f);
  const Quantizer q(df.range_lo, df.range_hi, df.precision);
  std::vector<std::uint8_t> vox(v.size() * std::size_t(df.precision));
  q.run(v.data(), ValueType::Float32, v.size(), vox.data());
  write_df3(path, b.size(), df.precision, vox.data());
}

// The data of one frame of one DensField, in the configuration's layout, with its access include.
void write_frame(const std::string& dir, const config::PovrayConfig& cfg, const config::DensFieldSpec& df,
                 const PatchMap& pm, const FieldFn& f, std::uint64_t frame) {
  if (cfg.layout == config::Layout::Seamless) {
    write_df3_of(dir + "/" + df3_path_seamless(df.id, frame), df, df.box.grown(df.halo()), f);
    write_text_atomic(dir, densfield_inc_path_seamless(df.id), densfield_inc_seamless(df));
    return;
  }
  for (const auto& [pid, boxes] : pm.at(df.id))
    for (std::size_t n = 0; n < boxes.size(); ++n)
      write_df3_of(dir + "/" + df3_path_patch(df.id, pid, int(n), frame), df, boxes[n].grown(df.halo()), f);
  write_text_atomic(dir, densfield_frame_inc_path(df.id, frame),
                    densfield_frame_inc(df, pm.at(df.id), frame));
}

// Globals.inc, the cameras and the user resources (all of them fixtures/blended-density.inc here).
void write_scene(const std::string& dir, const config::PovrayConfig& cfg, const PatchMap&) {
  write_text_atomic(dir, globals_inc_path(), globals_inc(cfg));
  for (const auto& cam : cfg.cameras) write_text_atomic(dir, camera_path(cam.id), camera_pov(cfg, cam));
  for (const auto& r : cfg.resources)
    if (!r.standard) write_text_atomic(dir, resource_path(r.index), test::fixture("blended-density.inc"));
}

test::PovrayRun render(const std::string& dir, int timestep, const std::string& extra = "") {
  return test::run_povray(dir, "+W" + std::to_string(kW) + " +H" + std::to_string(kH) +
                                   " +FP Declare=timestep=" + std::to_string(timestep) + " " + extra +
                                   " +ICam0.pov +Oout.ppm");
}

std::string squeeze(const std::string& s) {
  return std::regex_replace(s, std::regex("\\s+"), " ");
}

// --- Listing 4's slice, seen from above --------------------------------------------------------------

// The camera straight above the slice z = 25 (lattice point <25,25,120>), waLBerla y up in the image.
constexpr double kCamHeight = 120, kAngle = 50, kPlane = 24.5;

config::Camera top_camera() {
  config::Camera cam;
  cam.id = 0;
  cam.position = {25, 25, kCamHeight};
  cam.look_at = {25, 25, kPlane};
  cam.sky = config::Vec3{0, 1, 0};
  cam.angle = kAngle;
  return cam;
}

// The pixel that shows lattice point (x, y) of the slice.
std::pair<int, int> pixel_of(double x, double y) {
  const double k = (kW / 2.0) / ((kCamHeight - kPlane) * std::tan(kAngle / 2 * M_PI / 180));
  return {int(std::lround(kW / 2.0 + (x - 25) * k - 0.5)), int(std::lround(kH / 2.0 - (y - 25) * k - 0.5))};
}

// A "radial velocity": two bumps, 0.017 (the range's top, red in Listing 5's colour map) within half
// their radius, falling linearly to 0 at their radius. Bump A at (18, 34) crosses the patch border
// x = 25|26; bump B at (38, 20) crosses y = 20|21.
double velocity(double x, double y, double) {
  auto bump = [](double dx, double dy, double r) {
    return std::clamp(2.0 * (1.0 - std::hypot(dx, dy) / r), 0.0, 1.0);
  };
  return 0.017 * std::min(1.0, bump(x - 18, y - 34, 14) + bump(x - 38, y - 20, 8));
}

// Listing 4 on a 50^3 domain from two processes: rank 0 holds x 1..25, rank 1 x 26..50 in two patches.
PatchMap two_processes() {
  PatchMap pm;
  pm[0][0] = {test::cells({1, 1, 25}, {25, 50, 25})};
  pm[0][1] = {test::cells({26, 1, 25}, {50, 20, 25}), test::cells({26, 21, 25}, {50, 50, 25})};
  return pm;
}

Image render_slice(config::Layout layout, TempDir& dir) {
  auto cfg = test::listing4_config(layout);
  cfg.cameras.push_back(top_camera());
  const PatchMap pm = two_processes();
  write_scene(dir.path(), cfg, pm);
  write_frame(dir.path(), cfg, cfg.densfields[0], pm, velocity, 0);
  const auto run = render(dir.path(), 0);
  EXPECT_EQ(run.exit_code, 0) << run.log;
  return test::read_ppm(dir / "out.ppm");
}

void expect_slice_image(const Image& img) {
  ASSERT_EQ(img.width, kW);
  ASSERT_EQ(img.height, kH);
  auto at = [&](double x, double y) {
    const auto [c, r] = pixel_of(x, y);
    return img.mean(c, r);
  };
  // Bump centres: density 1 is red in Listing 5's colour map.
  for (auto [x, y] : {std::pair{18.0, 34.0}, std::pair{38.0, 20.0}}) {
    const auto p = at(x, y);
    EXPECT_GT(p.r, 120) << "bump at " << x << "," << y;
    EXPECT_GT(p.r, 2 * p.g + 10) << "bump at " << x << "," << y;
    EXPECT_GT(p.r, 2 * p.b + 10) << "bump at " << x << "," << y;
  }
  // Where the field is 0 (transparent in the colour map): only the almost transparent box, a dark grey.
  // These are bump A mirrored in x, in y and in the diagonal: the image is not flipped or transposed.
  for (auto [x, y] :
       {std::pair{36.0, 34.0}, std::pair{18.0, 12.0}, std::pair{34.0, 6.0}, std::pair{5.0, 5.0}}) {
    const auto p = at(x, y);
    EXPECT_LT(p.r + p.g + p.b, 130) << "field 0 at " << x << "," << y;
    EXPECT_LT(std::max({p.r, p.g, p.b}) - std::min({p.r, p.g, p.b}), 6)
        << "colour where the field is 0 at " << x << "," << y;
  }
  // Outside the slice: black background.
  for (auto [x, y] : {std::pair{25.0, -5.0}, std::pair{-8.0, 25.0}, std::pair{58.0, 25.0}}) {
    const auto p = at(x, y);
    EXPECT_LT(p.r + p.g + p.b, 6) << "outside at " << x << "," << y;
  }
}

TEST(Render, Listing4SlicePatchesLayout) {
  TempDir dir;
  expect_slice_image(render_slice(config::Layout::Patches, dir));
}

TEST(Render, Listing4SliceSeamlessLayoutMatchesPatches) {
  TempDir a, b;
  const Image seamless = render_slice(config::Layout::Seamless, a);
  expect_slice_image(seamless);
  const Image patches = render_slice(config::Layout::Patches, b);
  ASSERT_EQ(seamless.rgb.size(), patches.rgb.size());
  double sum = 0;
  std::size_t differ = 0;
  for (std::size_t i = 0; i < seamless.rgb.size(); ++i) {
    const int d = std::abs(int(seamless.rgb[i]) - int(patches.rgb[i]));
    sum += d;
    differ += d > 8;
  }
  EXPECT_LT(sum / double(seamless.rgb.size()), 0.5);
  EXPECT_LE(differ, seamless.rgb.size() / 200) << "channels differing by more than 8";
}

TEST(Render, MissingFrameStopsWithErrorNamingFrameAndFile) {
  for (auto layout : {config::Layout::Patches, config::Layout::Seamless}) {
    TempDir dir;
    auto cfg = test::listing4_config(layout);
    cfg.cameras.push_back(top_camera());
    const PatchMap pm = two_processes();
    write_scene(dir.path(), cfg, pm);
    write_frame(dir.path(), cfg, cfg.densfields[0], pm, velocity, 0);
    const auto run = render(dir.path(), 1);  // frame 1 was never written
    EXPECT_NE(run.exit_code, 0) << run.log;
    const std::string log = squeeze(run.log);
    const std::string file =
        layout == config::Layout::Patches ? "dat/DensField0_1.inc" : "dat/DensField0_1.df3";
    EXPECT_NE(log.find("frame 1 is not available"), std::string::npos) << run.log;
    EXPECT_NE(log.find("missing file " + file), std::string::npos) << run.log;
    EXPECT_NE(log.find("#error"), std::string::npos) << run.log;
  }
}

// Deviation from Listing 6, verified: its `density{function{...}}` declaration breaks Listing 5's macro.
TEST(Render, Listing6DensityDeclarationIsRejectedByPovray) {
  TempDir dir;
  auto cfg = test::listing4_config(config::Layout::Patches);
  cfg.cameras.push_back(top_camera());
  const PatchMap pm = test::one_patch_each(cfg);
  write_scene(dir.path(), cfg, pm);
  write_frame(dir.path(), cfg, cfg.densfields[0], pm, velocity, 0);
  std::string g = test::read_bytes(dir / "Globals.inc");
  const std::string ours =
      "#declare densfield0 = function{\n      // global access function for density values\n"
      "      densfunction0(x,y,z)\n}";
  const auto at = g.find(ours);
  ASSERT_NE(at, std::string::npos) << g;
  g.replace(at, ours.size(), "#declare densfield0 = density{function{ densfunction0(x,y,z) }}");
  test::write_bytes(dir / "Globals.inc", g);
  const auto run = render(dir.path(), 0);
  EXPECT_NE(run.exit_code, 0) << run.log;
  EXPECT_NE(run.log.find("Parse Error"), std::string::npos) << run.log;
}

// Without povvistype: the report's colour-mapped interior, 0 transparent, 1 red, and an invisible box.
TEST(Render, DefaultVisualizationWithoutVisType) {
  TempDir dir;
  auto cfg = test::listing4_config(config::Layout::Seamless);
  cfg.densfields[0].povvistype.reset();
  cfg.vistypes.clear();
  cfg.resources.clear();
  cfg.cameras.push_back(top_camera());
  write_scene(dir.path(), cfg, {});
  write_frame(dir.path(), cfg, cfg.densfields[0], {}, velocity, 0);
  const auto run = render(dir.path(), 0);
  ASSERT_EQ(run.exit_code, 0) << run.log;
  const Image img = test::read_ppm(dir / "out.ppm");
  for (auto [x, y] : {std::pair{18.0, 34.0}, std::pair{38.0, 20.0}}) {
    const auto [c, r] = pixel_of(x, y);
    const auto p = img.mean(c, r);
    EXPECT_GT(p.r, 120) << x << "," << y;
    EXPECT_LT(p.g + p.b, 20) << x << "," << y;
  }
  for (auto [x, y] : {std::pair{36.0, 34.0}, std::pair{5.0, 5.0}, std::pair{25.0, -5.0}}) {
    const auto [c, r] = pixel_of(x, y);
    const auto p = img.mean(c, r);
    EXPECT_LT(p.r + p.g + p.b, 6) << "field 0 is transparent: " << x << "," << y;
  }
}

// Listing 2's visualization type (every keyword) on Listing 4's DensField: the SDL parses and renders.
TEST(Render, Listing2VisTypeWithPhotonsRenders) {
  TempDir dir;
  auto cfg = test::listing4_config(config::Layout::Seamless);
  config::VisType vt;
  vt.id = 1;
  vt.texture = "DMFWood6";        // textures.inc
  vt.interior = "MineralOilInt";  // the user resource below
  vt.macro = "DensityInterior";   // the user resource below
  vt.hollow = true;
  vt.no_shadow = true;
  vt.photons = config::Photons{true, true, true, true};
  vt.track = vt.force = true;  // pe objects only: no effect on a DensField
  cfg.vistypes[1] = vt;
  cfg.densfields[0].povvistype = 1;
  cfg.resources = {test::standard_resource("textures.inc"), test::user_resource("MyResources.dat", 0)};
  cfg.cameras.push_back(top_camera());
  write_text_atomic(dir.path(), globals_inc_path(), globals_inc(cfg));
  write_text_atomic(dir.path(), camera_path(0), camera_pov(cfg, cfg.cameras[0]));
  write_text_atomic(dir.path(), resource_path(0),
                    "#declare MineralOilInt = interior { ior 1.2 }\n"
                    "#macro DensityInterior(dens)\n"
                    "interior { media { emission 1 density { function { dens(x,y,z) } } } }\n"
                    "#end\n");
  write_frame(dir.path(), cfg, cfg.densfields[0], {}, velocity, 0);
  const auto run = render(dir.path(), 0);
  EXPECT_EQ(run.exit_code, 0) << run.log;
  EXPECT_NE(test::read_bytes(dir / "Globals.inc").find("photons {"), std::string::npos);
}

// --- Listing 9's isosurface on Listing 7's DensField ------------------------------------------------

// The report's canal scene: Listings 4 and 7, camera and point light of Listing 1.
// Listing 9's isosurface wants the density interpolated (CellBox::grown: this test's f is defined beyond the
// domain, so the halo holds f there instead of the boundary cell the server repeats).
config::PovrayConfig canal_config(int interpolation = 1) {
  auto cfg = test::listings4and7_config(config::Layout::Patches);
  cfg.densfields[1].interpolation = interpolation;
  cfg.densfields[1].shipped = cfg.densfields[1].box.grown(interpolation);
  config::Camera cam;
  cam.id = 0;
  cam.position = {-25, -25, 75};
  cam.look_at = {25, 25, 25};
  config::PointLight light;
  light.position = {-25, -25, 75};
  cam.point_lights.push_back(light);
  config::AreaLight area;
  area.position = {10, 1, 40};
  area.lowerleft = {15, 0, 0};
  area.topright = {0, 0, 15};
  area.fade_distance = 120;
  area.fade_power = 1;
  cam.area_lights.push_back(area);
  cfg.cameras.push_back(cam);
  return cfg;
}

// Increased density in front of the obstacle: rho = 1.012 at (25, 18, 25), 1.0 beyond radius 10, so
// rho >= 1.006 within radius 5.
double density(double x, double y, double z) {
  return 1.0 +
         0.012 *
             std::max(0.0,
                      1.0 - std::sqrt((x - 25) * (x - 25) + (y - 18) * (y - 18) + (z - 25) * (z - 25)) / 10);
}

// Pixels where red clearly dominates (the isosurface's pigment is rgbt <0.9,0,0,0.1>).
int red_pixels(const Image& img) {
  int n = 0;
  for (std::size_t i = 0; i + 2 < img.rgb.size(); i += 3)
    n += img.rgb[i] > 40 && img.rgb[i] > img.rgb[i + 1] + 30 && img.rgb[i] > img.rgb[i + 2] + 30;
  return n;
}

TEST(Render, Listing9IsosurfaceOnListing7Renders) {
  const auto cfg = canal_config();
  const PatchMap pm = test::one_patch_each(cfg);
  auto zero = [](double, double, double) { return 0.0; };
  TempDir with, without;
  for (TempDir* dir : {&with, &without}) {
    write_scene(dir->path(), cfg, pm);
    write_frame(dir->path(), cfg, cfg.densfields[0], pm, zero, 0);
    write_frame(dir->path(), cfg, cfg.densfields[1], pm, density, 0);
  }
  // "Listing 9 shows a sample isosurface, that we appended to ./Globals.inc"
  std::string g = test::read_bytes(with / "Globals.inc");
  g += "\n" + test::fixture("isosurface.inc");
  g += "#debug concat(\"povstream-test: densfield1_interpolation=\", str(densfield1_interpolation,0,0), "
       "\"\\n\")\n";
  test::write_bytes(with / "Globals.inc", g);

  // Listing 8's spelling of the interpolation variable works as an alias.
  const auto run = render(with.path(), 0, "Declare=densfunction1_interpolation=1");
  ASSERT_EQ(run.exit_code, 0) << run.log;
  EXPECT_NE(run.log.find("povstream-test: densfield1_interpolation=1"), std::string::npos) << run.log;
  const auto control = render(without.path(), 0);
  ASSERT_EQ(control.exit_code, 0) << control.log;

  const int iso = red_pixels(test::read_ppm(with / "out.ppm"));
  const int none = red_pixels(test::read_ppm(without / "out.ppm"));
  EXPECT_GT(iso, 40) << "the isosurface is not visible";
  EXPECT_LT(none, 5) << "red without the isosurface";
}

// The same through a resource marked `append;` (res/resource1.inc, included at the end of Globals.inc).
TEST(Render, Listing9IsosurfaceAsAppendedResourceRenders) {
  const auto cfg = canal_config();
  const PatchMap pm = test::one_patch_each(cfg);
  auto zero = [](double, double, double) { return 0.0; };
  auto appended = cfg;
  auto iso_resource = test::user_resource("isosurface.inc", 1);
  iso_resource.append = true;
  appended.resources.push_back(iso_resource);
  TempDir via_resource;
  write_text_atomic(via_resource.path(), globals_inc_path(), globals_inc(appended));
  write_text_atomic(via_resource.path(), camera_path(0), camera_pov(appended, appended.cameras[0]));
  write_text_atomic(via_resource.path(), resource_path(0), test::fixture("blended-density.inc"));
  write_text_atomic(via_resource.path(), resource_path(1), test::fixture("isosurface.inc"));
  write_frame(via_resource.path(), appended, appended.densfields[0], pm, zero, 0);
  write_frame(via_resource.path(), appended, appended.densfields[1], pm, density, 0);
  const auto run2 = render(via_resource.path(), 0, "Declare=densfield1_interpolation=1");
  ASSERT_EQ(run2.exit_code, 0) << run2.log;
  EXPECT_GT(red_pixels(test::read_ppm(via_resource / "out.ppm")), 40);
}

// The df3s carry the halo of the DensField's `interpolation`: asking POV-Ray for more would wrap around at
// the faces, so it stops with what to change; asking for less works.
TEST(Render, InterpolationAboveTheDensFieldsIsRefused) {
  const auto cfg = canal_config(1);
  const PatchMap pm = test::one_patch_each(cfg);
  auto zero = [](double, double, double) { return 0.0; };
  TempDir dir;
  write_scene(dir.path(), cfg, pm);
  write_frame(dir.path(), cfg, cfg.densfields[0], pm, zero, 0);
  write_frame(dir.path(), cfg, cfg.densfields[1], pm, density, 0);
  const auto higher = render(dir.path(), 0, "Declare=densfield1_interpolation=2");
  EXPECT_NE(higher.exit_code, 0);
  EXPECT_NE(squeeze(higher.log)
                .find("povstream: DensField 1 (FIELD_DENS) was written for interpolation 1 (trilinear); "
                      "densfield1_interpolation 2 needs 'interpolation 2;' in its DensField block"),
            std::string::npos)
      << higher.log;
  const auto lower = render(dir.path(), 0, "Declare=densfield1_interpolation=0");
  EXPECT_EQ(lower.exit_code, 0) << lower.log;
}

// --- The free-surface material as a resource (fixtures/water.prm and free-surface.inc) ---------------

// A water layer drawn with the resource's texture and interior through a PovVisType with photons. Without
// the resource POV-Ray must fail on the undefined texture: the resource is what the picture comes from.
TEST(Render, FreeSurfaceMaterialFromResourceRenders) {
  config::Domain domain;
  domain.cells = {50, 50, 50};
  const auto cfg = config::load_povray(config::ParameterFile::load(test::fixture_path("water.prm")), domain);
  ASSERT_EQ(cfg.densfields.size(), 1u);
  ASSERT_EQ(cfg.resources.size(), 1u);
  ASSERT_EQ(cfg.cameras.size(), 1u);
  const auto& vt = cfg.vistypes.at(2);
  EXPECT_EQ(vt.texture, "FreeSurface");
  EXPECT_EQ(vt.interior, "WaterInt");
  ASSERT_TRUE(vt.photons.has_value());
  auto wave = [](double x, double y, double) { return 1.0 + 0.015 * std::sin(x / 4) * std::cos(y / 5); };
  TempDir with, without;
  for (TempDir* dir : {&with, &without}) {
    write_text_atomic(dir->path(), globals_inc_path(), globals_inc(cfg));
    write_text_atomic(dir->path(), camera_path(0), camera_pov(cfg, cfg.cameras[0]));
    write_frame(dir->path(), cfg, cfg.densfields[0], {}, wave, 0);
  }
  write_text_atomic(with.path(), resource_path(cfg.resources[0].index), test::fixture("free-surface.inc"));
  const std::string g = squeeze(test::read_bytes(with / "Globals.inc"));
  EXPECT_NE(g.find("texture { FreeSurface }"), std::string::npos) << g;
  EXPECT_NE(g.find("interior { WaterInt }"), std::string::npos) << g;
  EXPECT_NE(g.find("photons {"), std::string::npos) << g;

  const auto run = render(with.path(), 0);
  ASSERT_EQ(run.exit_code, 0) << run.log;
  // Clear water over the black background: what shows is the material's highlight of the light.
  const Image img = test::read_ppm(with / "out.ppm");
  ASSERT_EQ(img.width, kW);
  EXPECT_GT(std::count_if(img.rgb.begin(), img.rgb.end(), [](std::uint8_t v) { return v > 10; }), 50)
      << "nothing of the water is visible";
  const auto missing = render(without.path(), 0);
  EXPECT_NE(missing.exit_code, 0) << missing.log;
  EXPECT_NE(missing.log.find("res/resource0.inc"), std::string::npos) << missing.log;
}

// The photons povstream writes follow povstream_photons (every render declares it, --photons on|off):
// with 0 the water is no photon target, so POV-Ray shoots none although the resource asks for a photon
// map; undeclared (a hand-run povray) it is 1.
TEST(Render, PhotonsFollowPovstreamPhotons) {
  config::Domain domain;
  domain.cells = {50, 50, 50};
  const auto cfg = config::load_povray(config::ParameterFile::load(test::fixture_path("water.prm")), domain);
  TempDir dir;
  write_text_atomic(dir.path(), globals_inc_path(), globals_inc(cfg));
  write_text_atomic(dir.path(), camera_path(0), camera_pov(cfg, cfg.cameras[0]));
  write_text_atomic(dir.path(), resource_path(cfg.resources[0].index),
                    test::fixture("free-surface.inc") + "global_settings { photons { count 2000 } }\n");
  write_frame(
      dir.path(), cfg, cfg.densfields[0], {}, [](double, double, double) { return 1.0; }, 0);
  // POV-Ray's statistics count the photons shot, and print no such line when it shot none.
  const auto shot = [&](const std::string& declare) {
    const auto run = render(dir.path(), 0, declare);
    EXPECT_EQ(run.exit_code, 0) << run.log;
    std::smatch m;
    const std::regex re("Number of photons shot: *([0-9]+)");
    return std::regex_search(run.log, m, re) ? std::stol(m[1]) : 0L;
  };
  EXPECT_GT(shot("Declare=povstream_photons=1"), 0);
  EXPECT_GT(shot(""), 0);
  EXPECT_EQ(shot("Declare=povstream_photons=0"), 0);
}

}  // namespace
}  // namespace povstream::scene
