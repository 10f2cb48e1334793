// Soft shadows at render time: Cam<N>.pov turns its point lights into area lights when povstream_area_lights
// is declared above 0 (povstream render --area-lights N), sized by their distance to the look-at point, and
// leaves the povray block's own area lights alone. Rendered by the real POV-Ray 3.7: a wall's shadow on a
// floor has a hard edge with point lights and a penumbra of the predicted width with area lights.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "configs.hpp"
#include "povstream/scene/atomic_file.hpp"
#include "povstream/scene/scene_writer.hpp"
#include "support.hpp"

namespace povstream::scene {
namespace {

using test::Image;
using test::TempDir;

constexpr int kW = 240, kH = 180;
constexpr double kCamHeight = 120, kAngle = 30;

// A white floor (lattice z = 0) and a wall standing on it at x 9..10, 20 cells high, across the whole y
// range (the resource's SDL is POV-Ray's <x,z,y>). The light at lattice (-30, 25, 80) throws the shadow of
// the wall's top edge onto the floor at x = 10 + 20 / 1.5 = 23.3.
constexpr double kLightX = -30, kLightZ = 80, kWallX = 10, kWallTop = 20;
const char* kScene =
    "background { rgb 0 }\n"
    "plane { y, 0 pigment { rgb 1 } finish { ambient 0 diffuse 1 } }\n"
    "box { <9, 0, -100>, <10, 20, 200> pigment { rgb 1 } finish { ambient 0 diffuse 1 } }\n";

config::PovrayConfig wall_config() {
  config::PovrayConfig cfg;
  cfg.domain = {50, 50, 50};
  cfg.stamp = false;
  cfg.resources = {test::user_resource("Wall.inc", 0)};
  config::Camera cam;
  cam.position = {25, 25, kCamHeight};
  cam.look_at = {25, 25, 0};
  cam.sky = config::Vec3{0, 1, 0};
  cam.angle = kAngle;
  config::PointLight light;
  light.position = {kLightX, 25, kLightZ};
  cam.point_lights.push_back(light);
  cfg.cameras.push_back(cam);
  return cfg;
}

void write_scene(const TempDir& dir, const config::PovrayConfig& cfg) {
  write_text_atomic(dir.path(), globals_inc_path(), globals_inc(cfg));
  write_text_atomic(dir.path(), camera_path(0), camera_pov(cfg, cfg.cameras[0]));
  write_text_atomic(dir.path(), resource_path(0), kScene);
}

Image render(const TempDir& dir, const std::string& extra, const std::string& out) {
  const auto run = test::run_povray(dir.path(), "+W" + std::to_string(kW) + " +H" + std::to_string(kH) +
                                                    " +FP Declare=timestep=0 " + extra + " +ICam0.pov +O" + out);
  EXPECT_EQ(run.exit_code, 0) << run.log;
  return test::read_ppm(dir / out);
}

// The picture's column of lattice x on the floor (the camera looks straight down at x = 25).
double column_of(double x) {
  const double half = kCamHeight * std::tan(kAngle / 2 * M_PI / 180);  // lattice units, half the width
  return ((x - 25) / half + 1) / 2 * kW;
}

// Brightness along the picture's middle row, from just right of the wall to the floor's lit part.
struct Edge {
  double dark = 0, lit = 0;  // the floor's light in the shadow and in the light (linear, 0..1)
  int between = 0;           // columns between the two (neither within 10 % of the step of either)
  double middle = 0;         // the column where the brightness crosses half the step
};

Edge shadow_edge(const Image& img) {
  const int row = kH / 2, c0 = int(column_of(kWallX + 2)), c1 = int(column_of(45));
  std::vector<double> v;
  // The light itself: POV-Ray writes the picture sRGB-encoded (its default File_Gamma).
  const auto linear = [](double p) {
    p /= 255;
    return p <= 0.04045 ? p / 12.92 : std::pow((p + 0.055) / 1.055, 2.4);
  };
  for (int c = c0; c <= c1; ++c) v.push_back(linear(img.mean(c, row, 0).r));
  Edge e;
  e.dark = *std::min_element(v.begin(), v.begin() + 5);
  e.lit = *std::max_element(v.end() - 5, v.end());
  const double step = e.lit - e.dark;
  // The middle: where a step with the same light (the row's integral) would be; jitter's noise in the
  // penumbra averages out there, unlike at a threshold's first crossing.
  e.middle = c0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (v[i] > e.dark + 0.1 * step && v[i] < e.lit - 0.1 * step) ++e.between;
    e.middle += (e.lit - std::clamp(v[i], e.dark, e.lit)) / step;
  }
  return e;
}

TEST(AreaLights, PointLightsBecomeOrientedDiscsSizedByTheirDistanceOnlyWhenDeclared) {
  const auto cfg = wall_config();
  const std::string c = camera_pov(cfg, cfg.cameras[0]);
  // A scene rendered without the declaration keeps its point lights.
  EXPECT_TRUE(test::contains_tokens(c, "#ifndef (povstream_area_lights) #declare povstream_area_lights = 0; #end"))
      << c;
  EXPECT_TRUE(test::contains_tokens(
      c,
      "light_source{ <-30, 80, 25> color rgb <1, 1, 1> #if (povstream_area_lights > 0) "
      "area_light x * 0.1 * vlength(<-30, 80, 25> - povstream_camera_look_at), "
      "z * 0.1 * vlength(<-30, 80, 25> - povstream_camera_look_at), "
      "povstream_area_lights, povstream_area_lights adaptive 1 jitter circular orient #end }"))
      << c;
  // The declaration comes before the lights that test it, the look-at point before its first use.
  EXPECT_LT(c.find("#declare povstream_camera_look_at"), c.find("#ifndef (povstream_area_lights)"));
  EXPECT_LT(c.find("#ifndef (povstream_area_lights)"), c.find("light_source"));
}

TEST(AreaLights, TheBlocksOwnAreaLightsStayAsTheyAre) {
  auto cfg = wall_config();
  auto& cam = cfg.cameras[0];
  cam.point_lights.clear();
  config::AreaLight al;
  al.position = {10, 1, 40};
  al.lowerleft = {15, 0, 0};
  al.topright = {0, 0, 15};
  al.sample_x = al.sample_y = 3;
  cam.area_lights.push_back(al);
  const std::string c = camera_pov(cfg, cam);
  EXPECT_EQ(c.find("povstream_area_lights"), std::string::npos) << c;
  EXPECT_TRUE(test::contains_tokens(
      c, "light_source{ <10, 40, 1> color rgb <1, 1, 1> area_light <15, 0, 0>, <0, 15, 0>, 3, 3 }"))
      << c;
}

TEST(AreaLights, TheShadowsEdgeIsHardWithPointLightsAndSoftWithAreaLights) {
  TempDir dir;
  write_scene(dir, wall_config());
  // Where the wall's top edge throws the shadow of a light at (px, pz) onto the floor (lattice x).
  const auto floor_hit = [](double px, double pz) { return kWallX + (kWallX - px) * kWallTop / (pz - kWallTop); };
  const Edge hard = shadow_edge(render(dir, "", "point.ppm"));
  const Edge zero = shadow_edge(render(dir, "Declare=povstream_area_lights=0", "zero.ppm"));
  const Edge soft = shadow_edge(render(dir, "Declare=povstream_area_lights=5", "area.ppm"));
  // Both light the floor alike and leave the shadow dark (ambient 0, one light).
  for (const Edge* e : {&hard, &zero, &soft}) {
    EXPECT_LT(e->dark, 0.01);
    EXPECT_GT(e->lit, 0.5);
  }
  // The point light's edge falls where the wall's top edge throws it.
  EXPECT_NEAR(hard.middle, column_of(floor_hit(kLightX, kLightZ)), 1.5);
  // A point light: a step, at most one pixel in between (no antialiasing). Declaring 0 is the same.
  EXPECT_LE(hard.between, 1);
  EXPECT_EQ(zero.between, hard.between);
  // The disc is 0.1 of the light's distance to the look-at point (lattice (25, 25, 0)) across and faces
  // the wall's top edge (orient). The penumbra on the floor lies between the shadows the edge throws from
  // the disc's two ends, in the plane y = 25: its full width.
  const double radius = 0.05 * std::hypot(25 - kLightX, kLightZ);
  const double ex = kWallX - kLightX, ez = kWallTop - kLightZ, len = std::hypot(ex, ez);
  const double penumbra = std::fabs(floor_hit(kLightX - radius * ez / len, kLightZ + radius * ex / len) -
                                    floor_hit(kLightX + radius * ez / len, kLightZ - radius * ex / len));
  // The area light's edge: the light the row gets is that of a step at the disc's mean shadow position,
  // each point of the disc weighted by its chord's length (the disc's extent along the edge).
  double sum = 0, weight = 0;
  for (int i = -100; i <= 100; ++i) {
    const double u = radius * i / 100.5, w = std::sqrt(radius * radius - u * u);
    sum += w * floor_hit(kLightX - u * ez / len, kLightZ + u * ex / len);
    weight += w;
  }
  EXPECT_NEAR(soft.middle, column_of(sum / weight), 2);
  const double pixels = penumbra / (2 * kCamHeight * std::tan(kAngle / 2 * M_PI / 180)) * kW;
  // A straight edge across a uniform disc hides 10 % of it at 0.69 of its radius from the centre: the
  // 10..90 % part of the penumbra is 0.69 of its full width (jitter and the adaptive sampling blur that).
  EXPECT_GT(soft.between, 0.4 * pixels) << "a penumbra of " << pixels << " px, 10..90 %: " << 0.69 * pixels;
  EXPECT_LT(soft.between, 0.95 * pixels) << "a penumbra of " << pixels << " px, 10..90 %: " << 0.69 * pixels;
}

}  // namespace
}  // namespace povstream::scene
