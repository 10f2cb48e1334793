// Rigid objects in the scene: the rotation convention (P R P, not a reordered quaternion) proved with the
// corners of a rotated box computed both ways and by the real POV-Ray, and the frame's include: shapes, vis
// types, declarations, tracks (one point, repeated points) and forces (zero, tiny, the run's largest).
#include "povstream/scene/objects.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include "povstream/scene/scene_writer.hpp"
#include "support.hpp"

namespace povstream::scene {
namespace {

using config::Vec3;

Vec3 swap_yz(const Vec3& v) {
  return {v.x, v.z, v.y};
}

std::array<double, 4> unit(std::array<double, 4> q) {
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  for (auto& c : q) c /= n;
  return q;
}

// The eight corners of a box of edge lengths `size` (body x, y, z) in the body's frame.
std::vector<Vec3> body_corners(const Vec3& size) {
  std::vector<Vec3> c;
  for (int i = 0; i < 8; ++i)
    c.push_back(
        {(i & 1 ? 0.5 : -0.5) * size.x, (i & 2 ? 0.5 : -0.5) * size.y, (i & 4 ? 0.5 : -0.5) * size.z});
  return c;
}

// Way 1, in the solver's frame: R b + t, then written as POV-Ray <x, z, y>.
Vec3 corner_via_solver(const std::array<double, 4>& q, const Vec3& t, const Vec3& b) {
  const Vec3 p = apply_matrix(quaternion_matrix(q), b);
  return swap_yz({p.x + t.x, p.y + t.y, p.z + t.z});
}

// Way 2, in POV-Ray's frame: the body in POV-Ray's axes (P b), `rotate object_rotation`, `translate P t`.
Vec3 corner_via_pov(const std::array<double, 4>& q, const Vec3& t, const Vec3& b) {
  const Vec3 p = apply_matrix(pov_rotate_matrix(object_rotation_angles(q)), swap_yz(b));
  const Vec3 tp = swap_yz(t);
  return {p.x + tp.x, p.y + tp.y, p.z + tp.z};
}

double distance(const Vec3& a, const Vec3& b) {
  return std::sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) + (a.z - b.z) * (a.z - b.z));
}

TEST(ObjectRotation, BoxCornersAgreeComputedInTheSolversFrameAndInPovRaysFrame) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g;
  const Vec3 size{2, 3, 5}, t{10.5, 20.25, 30.125};
  double worst_reordered = 0;
  for (int n = 0; n < 200; ++n) {
    const auto q = unit({g(rng), g(rng), g(rng), g(rng)});
    for (const Vec3& b : body_corners(size)) {
      EXPECT_NEAR(distance(corner_via_solver(q, t, b), corner_via_pov(q, t, b)), 0, 1e-11);
      // The quaternion with y and z reordered is another rotation: its corners are elsewhere.
      const std::array<double, 4> reordered{q[0], q[1], q[3], q[2]};
      const Vec3 p = apply_matrix(quaternion_matrix(reordered), swap_yz(b));
      worst_reordered =
          std::max(worst_reordered, distance({p.x + t.x, p.y + t.z, p.z + t.y}, corner_via_solver(q, t, b)));
    }
  }
  EXPECT_GT(worst_reordered, 1.0) << "a reordered quaternion would have been right too";
}

TEST(ObjectRotation, AQuarterTurnAboutTheSolversZAxisIsOneAboutPovRaysYAxis) {
  // 90 degrees about solver z (right-handed: x -> y). In POV-Ray's axes solver z is y and solver y is z,
  // so x -> z: rotate <0, -90, 0> (POV-Ray's rotate about y by +90 takes x to -z).
  const double h = std::sqrt(0.5);
  const Vec3 a = object_rotation_angles({h, 0, 0, h});
  EXPECT_NEAR(a.x, 0, 1e-12);
  EXPECT_NEAR(a.y, -90, 1e-12);
  EXPECT_NEAR(a.z, 0, 1e-12);
  const Vec3 p = corner_via_pov({h, 0, 0, h}, {0, 0, 0}, {1, 0, 0});
  EXPECT_NEAR(distance(p, {0, 0, 1}), 0, 1e-12) << "solver +y is POV-Ray +z";
}

TEST(ObjectRotation, AnglesReproduceTheMatrixAlsoAtGimbalLock) {
  const double h = std::sqrt(0.5);
  // About solver y by +-90 degrees and about solver z by +-90 degrees after something else: ay = +-90.
  for (const auto& q :
       {std::array<double, 4>{h, 0, h, 0}, std::array<double, 4>{h, 0, -h, 0},
        std::array<double, 4>{h, 0, 0, h}, unit({0.5, 0.5, 0.5, 0.5}), unit({0.3, 0.0, 0.0, 0.95}),
        std::array<double, 4>{1, 0, 0, 0}, std::array<double, 4>{0, 1, 0, 0}}) {
    const Mat3 want = swap_yz_conjugate(quaternion_matrix(q));
    const Mat3 got = pov_rotate_matrix(object_rotation_angles(q));
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) EXPECT_NEAR(got[i][j], want[i][j], 1e-12) << i << "," << j;
  }
}

// The real POV-Ray: vrotate by object<id>_rotation plus object<id>_position, and vtransform by the
// include's own `rotate ... translate ...`, put the body's corners where the C++ computes them.
TEST(ObjectRotation, PovRayPutsTheBoxCornersWhereTheSolversRotationDoes) {
  test::TempDir dir;
  config::PovrayConfig cfg;
  ObjectsFrame f;
  const std::vector<std::array<double, 4>> qs = {
      unit({0.9, 0.3, -0.2, 0.4}), unit({0.2, -0.7, 0.6, 0.3}), {std::sqrt(0.5), 0, std::sqrt(0.5), 0}};
  const Vec3 size{2, 3, 5};
  for (std::size_t k = 0; k < qs.size(); ++k) {
    FrameObject o;
    o.state.id = 10 + k;
    o.state.shape = 2;
    o.state.size = size;
    o.state.position = {10.5 + k, 20.25, 30.125 - k};
    o.state.rotation = qs[k];
    f.objects.push_back(o);
  }
  test::write_bytes(dir / objects_frame_inc_path(0), objects_frame_inc(cfg, f));
  std::string pov =
      "#version 3.7;\n#include \"transforms.inc\"\n#include \"dat/Objects_0.inc\"\n#fopen out "
      "\"corners.txt\" write\n";
  for (std::size_t k = 0; k < qs.size(); ++k) {
    const std::string id = std::to_string(10 + k);
    for (const Vec3& b : body_corners(size)) {
      // The body's corner in POV-Ray's axes (y and z swapped), 17 digits.
      std::ostringstream c;
      c.precision(17);
      c << "<" << b.x << ", " << b.z << ", " << b.y << ">";
      pov +=
          "#declare P = vrotate(" + c.str() + ", object" + id + "_rotation) + object" + id + "_position;\n";
      pov += "#declare T = vtransform(" + c.str() + ", transform { rotate object" + id +
             "_rotation translate object" + id + "_position });\n";
      pov += "#write (out, vstr(3, P, \" \", 0, 12), \" \", vstr(3, T, \" \", 0, 12), \"\\n\")\n";
    }
  }
  pov += "#fclose out\ncamera { location <0, 0, -10> look_at <0, 0, 0> }\n";
  test::write_bytes(dir / "corners.pov", pov);
  const auto run = test::run_povray(dir.path(), "+W8 +H8 +Icorners.pov +Ocorners.png");
  ASSERT_EQ(run.exit_code, 0) << run.log;
  std::ifstream in(dir / "corners.txt");
  std::size_t rows = 0;
  for (std::size_t k = 0; k < qs.size(); ++k)
    for (const Vec3& b : body_corners(size)) {
      Vec3 p, tr;
      ASSERT_TRUE(in >> p.x >> p.y >> p.z >> tr.x >> tr.y >> tr.z);
      const Vec3 want = corner_via_solver(qs[k], f.objects[k].state.position, b);
      EXPECT_NEAR(distance(p, want), 0, 1e-9) << "object " << k;
      EXPECT_NEAR(distance(tr, want), 0, 1e-9) << "object " << k;
      ++rows;
    }
  EXPECT_EQ(rows, 8 * qs.size());
}

// --- the frame's include ---------------------------------------------------------------------------------

config::PovrayConfig vis_types() {
  config::PovrayConfig cfg;
  config::VisType a, b, c;
  a.id = 1, a.texture = "pigment{ rgb <0,0,1> }", a.track = a.force = true;
  b.id = 2, b.texture = "T_Stone1", b.interior = "interior { ior 1.3 }", b.no_shadow = true;
  c.id = 3, c.hollow = true, c.track = true;
  cfg.vistypes = {{1, a}, {2, b}, {3, c}};
  return cfg;
}

ObjectState state(std::uint64_t id, int shape, int vis, Vec3 pos) {
  ObjectState s;
  s.id = id;
  s.shape = shape;
  s.vis_type = vis;
  s.size = {1, 2, 3};
  s.position = pos;
  return s;
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(ObjectsInclude, EveryShapeWithItsVisTypeOrTheDefaultTexture) {
  const auto cfg = vis_types();
  ObjectsFrame f;
  f.frame = 4;
  f.step = 40;
  for (int shape = 1; shape <= 5; ++shape) {
    FrameObject o;
    o.state = state(std::uint64_t(shape), shape, shape == 1 ? 2 : shape == 2 ? 9 : 0, {1, 2, 3});
    f.objects.push_back(o);
  }
  f.objects[2].state.size = {0.5, 0, 0};  // a capsule without a cylindrical part
  const std::string t = objects_frame_inc(cfg, f);
  EXPECT_NE(t.find("// Objects, frame 4 (step 40): 5 known"), std::string::npos) << t;
  EXPECT_NE(
      t.find(
          "sphere { <0, 0, 0>, 1\n   texture {\n      T_Stone1\n   }\n   interior { ior 1.3 }\n   no_shadow\n"
          "   rotate <0, 0, 0> // object1_rotation\n   translate <1, 3, 2> // object1_position\n}"),
      std::string::npos)
      << "the vis type's modifiers, then the object's place " << t;
  EXPECT_NE(
      t.find("box { <-0.5, -1.5, -1>, <0.5, 1.5, 1>\n   // povvistype 9 is not defined: the default texture"),
      std::string::npos)
      << "the box's body y and z swapped" << t;
  EXPECT_NE(t.find("// object 3: capsule, vis type 0\nsphere { <0, 0, 0>, 0.5\n"), std::string::npos) << t;
  EXPECT_NE(t.find("cylinder { <-1, 0, 0>, <1, 0, 0>, 1\n"), std::string::npos) << t;
  EXPECT_NE(t.find("plane { <0, 1, 0>, 0\n"), std::string::npos) << t;
  EXPECT_EQ(count(t, "_rotation\n   translate <"), 5u);
  EXPECT_NE(t.find("#declare object2_position = <1, 3, 2>;\n#declare object2_rotation = <0, 0, 0>;\n"
                   "#declare object2_present = true;"),
            std::string::npos)
      << t;
  EXPECT_EQ(t.find("nan"), std::string::npos);
}

TEST(ObjectsInclude, AnAbsentObjectKeepsItsDeclarationsAndIsNotDrawn) {
  const auto cfg = vis_types();
  ObjectsFrame f;
  FrameObject o;
  o.state = state(7, 1, 1, {4, 5, 6});
  o.present = false;
  const std::vector<Vec3> track{{1, 1, 1}, {4, 5, 6}};
  o.track = track.data();
  o.track_points = track.size();
  f.objects.push_back(o);
  const std::string t = objects_frame_inc(cfg, f);
  EXPECT_NE(t.find("#declare object7_position = <4, 6, 5>;"), std::string::npos) << t;
  EXPECT_NE(t.find("#declare object7_present = false;"), std::string::npos) << t;
  EXPECT_EQ(t.find("sphere {"), std::string::npos) << t;
  EXPECT_EQ(t.find("cone {"), std::string::npos) << t;
}

TEST(ObjectsInclude, TracksOfOnePointOfRepeatedPointsAndOfAPath) {
  const auto cfg = vis_types();
  ObjectsFrame f;
  FrameObject o;
  o.state = state(3, 1, 3, {2, 2, 2});
  const std::vector<Vec3> one{{2, 2, 2}};
  const std::vector<Vec3> same{{2, 2, 2}, {2, 2, 2}, {2, 2, 2 + 1e-9}};
  const std::vector<Vec3> path{{0, 0, 0}, {1, 0, 0}, {1, 0, 0}, {2, 2, 2}};
  o.track = one.data();
  o.track_points = one.size();
  f.objects = {o};
  std::string t = objects_frame_inc(cfg, f);
  EXPECT_NE(t.find("// track of object 3: 1 positions from frame 0\nsphere { <2, 2, 2>, 0.15\n"),
            std::string::npos)
      << t;
  EXPECT_EQ(t.find("cylinder"), std::string::npos);
  f.objects[0].track = same.data();
  f.objects[0].track_points = same.size();
  t = objects_frame_inc(cfg, f);
  EXPECT_EQ(t.find("cylinder"), std::string::npos) << "no zero-length cylinder " << t;
  EXPECT_NE(t.find("sphere { <2, 2, 2>, 0.15\n"), std::string::npos) << t;
  f.objects[0].track = path.data();
  f.objects[0].track_points = path.size();
  t = objects_frame_inc(cfg, f);
  EXPECT_EQ(count(t, "   cylinder {"), 2u) << t;
  EXPECT_NE(t.find("cylinder { <0, 0, 0>, <1, 0, 0>, 0.15 }\n   sphere { <1, 0, 0>, 0.15 }\n"
                   "   cylinder { <1, 0, 0>, <2, 2, 2>, 0.15 }"),
            std::string::npos)
      << t;
  // The track has the object's colour: the default texture (vis type 3 has none), no shadow.
  EXPECT_NE(t.find("   texture { pigment { rgb <1, 0.55, 0.1> } finish { phong 0.5 } }\n   no_shadow\n}"),
            std::string::npos)
      << t;
  // A vis type without `track` draws none.
  f.objects[0].state.vis_type = 2;
  EXPECT_EQ(objects_frame_inc(cfg, f).find("track of"), std::string::npos);
}

TEST(ObjectsInclude, ForcesScaleWithTheRunsLargestAndZeroOrTinyForcesDrawNothing) {
  const auto cfg = vis_types();
  ObjectsFrame f;
  f.force_length = 8;
  f.max_force = 4;
  FrameObject o;
  o.state = state(1, 1, 1, {1, 2, 3});
  o.state.force = {0, 0, 2};  // half the largest: length 4 along solver z = POV-Ray y
  f.objects = {o};
  std::string t = objects_frame_inc(cfg, f);
  EXPECT_NE(
      t.find("cone { <1, 3, 2>, 0.4, <1, 7, 2>, 0\n   texture {\n      pigment{ rgb <0,0,1> }\n   }\n}"),
      std::string::npos)
      << t;
  for (const Vec3 force : {Vec3{0, 0, 0}, Vec3{0, 0, 1e-7}}) {
    f.objects[0].state.force = force;
    t = objects_frame_inc(cfg, f);
    EXPECT_EQ(t.find("cone {"), std::string::npos) << t;
    EXPECT_NE(t.find("not drawn"), std::string::npos) << t;
  }
  // No force yet in the run (max 0): nothing, and no division by zero.
  f.max_force = 0;
  t = objects_frame_inc(cfg, f);
  EXPECT_EQ(t.find("cone {"), std::string::npos);
  EXPECT_EQ(t.find("nan"), std::string::npos);
}

TEST(ObjectsInclude, NumbersAreWrittenAsPovNumberWritesThem) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  std::uniform_int_distribution<int> e(-30, 30);
  std::vector<double> values{
      0.0,  -0.0,   1.0, 0.1, 0.3, 1.015 - 0.995, 1e-300, 5e-324, 1.7976931348623157e308, 123456789.123456789,
      -2.5, 1.0 / 3};
  for (int i = 0; i < 100000; ++i) values.push_back(u(rng) * std::pow(10.0, e(rng)));
  for (double v : values) ASSERT_EQ(pov_number_fast(v), pov_number(v)) << v;
  EXPECT_THROW(pov_number_fast(std::nan("")), std::invalid_argument);
}

TEST(ObjectsInclude, GlobalsSectionIncludesTheFrameByTimestepWhenItExists) {
  const std::string s = objects_section(config::PovrayConfig{});
  EXPECT_NE(s.find("#if (file_exists(concat(\"dat/Objects_\", str(timestep,0,0), \".inc\")))\n"
                   "   #include concat(\"dat/Objects_\", str(timestep,0,0), \".inc\")\n#end\n"),
            std::string::npos)
      << s;
  EXPECT_EQ(objects_frame_inc_path(12), "dat/Objects_12.inc");
}

// Everything the include can draw, rendered by the real POV-Ray: every shape rotated, tracks of one,
// repeated and many points, forces large, tiny and zero, an absent object.
TEST(ObjectsInclude, EveryShapeTrackAndForceRendersInPovRay) {
  const auto cfg = vis_types();
  ObjectsFrame f;
  f.max_force = 2;
  f.force_length = 3;
  const std::vector<Vec3> one{{1, 1, 1}}, same{{2, 2, 2}, {2, 2, 2}},
      path{{0, 0, 0}, {1, 1, 0}, {1, 1, 0}, {3, 2, 1}};
  const std::vector<Vec3>* tracks[3] = {&one, &same, &path};
  for (int shape = 1; shape <= 5; ++shape)
    for (int k = 0; k < 3; ++k) {
      FrameObject o;
      o.state = state(std::uint64_t(10 * shape + k), shape, k == 2 ? 3 : 1, {double(shape), double(k), 1});
      o.state.rotation = unit({0.9, 0.1 * k, -0.3, 0.2 * shape});
      o.state.force = k == 0 ? Vec3{2, 0, 0} : k == 1 ? Vec3{0, 1e-9, 0} : Vec3{0, 0, 0};
      o.track = tracks[k]->data();
      o.track_points = tracks[k]->size();
      o.present = !(shape == 2 && k == 1);
      f.objects.push_back(o);
    }
  test::TempDir dir;
  test::write_bytes(dir / objects_frame_inc_path(0), objects_frame_inc(cfg, f));
  test::write_bytes(
      dir / "all.pov",
      "#version 3.7;\n#include \"colors.inc\"\n#include \"stones.inc\"\n#include \"dat/Objects_0.inc\"\n"
      "camera { location <5, 20, -20> look_at <3, 0, 2> }\nlight_source { <0, 50, -50> rgb 1 }\n");
  const auto run = test::run_povray(dir.path(), "+W32 +H24 +FP +Iall.pov +Oall.ppm");
  EXPECT_EQ(run.exit_code, 0) << run.log;
  // Without the declarations (a scene of very many objects): the objects do not need them.
  const auto bare =
      test::run_povray(dir.path(), "+W32 +H24 +FP Declare=object_declarations=0 +Iall.pov +Obare.ppm");
  EXPECT_EQ(bare.exit_code, 0) << bare.log;
  EXPECT_EQ(test::read_ppm(dir / "all.ppm").rgb, test::read_ppm(dir / "bare.ppm").rgb) << "the same picture";
}

}  // namespace
}  // namespace povstream::scene
