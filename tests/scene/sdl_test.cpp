// The SDL text generators: numbers, coordinates, paths, access functions, vis types, cameras, Globals.inc.
#include <gtest/gtest.h>

#include <limits>

#include "configs.hpp"
#include "povstream/scene/df3.hpp"
#include "povstream/scene/scene_writer.hpp"
#include "support.hpp"

namespace povstream::scene {
namespace {

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

using test::contains_tokens;

TEST(Sdl, Numbers) {
  EXPECT_EQ(pov_number(0), "0");
  EXPECT_EQ(pov_number(-0.0), "0");
  EXPECT_EQ(pov_number(24), "24");
  EXPECT_EQ(pov_number(-25), "-25");
  EXPECT_EQ(pov_number(0.017), "0.017");
  EXPECT_EQ(pov_number(1.02 - 0.98), "0.04");
  EXPECT_EQ(pov_number(0.1 + 0.2), "0.3");
  EXPECT_EQ(pov_number(1.0 / 3.0), "0.333333333333333");
  EXPECT_EQ(pov_number(1e-20), "1e-20");
  EXPECT_EQ(pov_number(123456789012.5), "123456789012.5");
  EXPECT_THROW(pov_number(std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
  EXPECT_THROW(pov_number(std::numeric_limits<double>::infinity()), std::invalid_argument);
}

TEST(Sdl, VectorsSwapYAndZ) {
  EXPECT_EQ(pov_vector({-25, -25, 75}), "<-25, 75, -25>");
  EXPECT_EQ(pov_vector({10, 1, 40}), "<10, 40, 1>");
  EXPECT_EQ(pov_vector({0.5, 1.25, 2}), "<0.5, 2, 1.25>");
  EXPECT_EQ(pov_color({1, 0.5, 0}), "<1, 0.5, 0>");
}

TEST(Sdl, Paths) {
  EXPECT_EQ(df3_path_patch(0, 0, 0, 0), "dat/0/DensField0Patch0_0.df3");
  EXPECT_EQ(df3_path_patch(1, 3, 2, 17), "dat/3/DensField1Patch2_17.df3");
  EXPECT_EQ(df3_path_seamless(2, 5), "dat/DensField2_5.df3");
  EXPECT_EQ(densfield_frame_inc_path(1, 17), "dat/DensField1_17.inc");
  EXPECT_EQ(densfield_inc_path_seamless(1), "dat/DensField1.inc");
  EXPECT_EQ(resource_path(0), "res/resource0.inc");
  EXPECT_EQ(camera_path(2), "Cam2.pov");
  EXPECT_EQ(globals_inc_path(), "Globals.inc");
}

TEST(Sdl, PatchAccessFunctionMapsWorldToUnitCube) {
  const auto df = test::listing7_densfield(1);
  // process 2 has two patches of Listing 7's box
  const std::vector<config::CellBox> boxes{test::cells({10, 10, 1}, {25, 25, 50}),
                                           test::cells({26, 10, 1}, {40, 25, 50})};
  const std::string inc = densfield_inc_patches(df, 2, boxes);
  // df3 axes are waLBerla's: u = (x-(lo.x-1))/nx, v = (z-(lo.y-1))/ny, w = (y-(lo.z-1))/nz
  EXPECT_TRUE(contains_tokens(inc,
                              "#declare densfunction1process2 = function{ "
                              "densfunction1process2patch0((x-9)/16, (z-9)/16, y/50) + "
                              "densfunction1process2patch1((x-25)/15, (z-9)/16, y/50) }"))
      << inc;
  // the frame's file, its existence check, the pattern with the interpolation variable
  EXPECT_TRUE(contains_tokens(inc, "concat(\"dat/2/DensField1Patch0_\", str(timestep,0,0), \".df3\")"))
      << inc;
  EXPECT_TRUE(contains_tokens(inc, "concat(\"dat/2/DensField1Patch1_\", str(timestep,0,0), \".df3\")"))
      << inc;
  EXPECT_TRUE(contains_tokens(inc, "#if (!file_exists(povstream_df3_file))")) << inc;
  EXPECT_TRUE(contains(inc, "#error concat(")) << inc;
  EXPECT_TRUE(contains_tokens(inc,
                              "#declare densfunction1process2patch0 = function{ pattern{ density_file df3 "
                              "povstream_df3_file interpolate densfield1_interpolation } }"))
      << inc;
  // a process without patches of this DensField
  EXPECT_TRUE(
      contains_tokens(densfield_inc_patches(df, 4, {}), "#declare densfunction1process4 = function{ 0 }"));
}

TEST(Sdl, SeamlessAccessFunction) {
  const auto df = test::listing4_densfield();
  const std::string inc = densfield_inc_seamless(df);
  EXPECT_TRUE(
      contains_tokens(inc, "#declare densfunction0 = function{ densfunction0patch(x/50, z/50, (y-24)) }"))
      << inc;
  EXPECT_TRUE(contains_tokens(inc, "concat(\"dat/DensField0_\", str(timestep,0,0), \".df3\")")) << inc;
}

// With interpolation the df3 holds h more layers, the lookup is shifted by half a voxel when POV-Ray
// interpolates, the patch counts only inside its own cells, and a higher interpolation stops POV-Ray.
TEST(Sdl, InterpolatedAccessFunctionReadsTheHaloAndShiftsHalfAVoxel) {
  auto df = test::listing7_densfield(1);  // cells <10,10,1> to <40,25,50>
  df.interpolation = 1;
  const std::string inc = densfield_inc_seamless(df);
  EXPECT_TRUE(contains_tokens(
      inc, "#declare povstream_densfield1_shift = select(densfield1_interpolation, 0, 0, 0.5);"))
      << inc;
  EXPECT_TRUE(contains_tokens(inc,
                              "#declare densfunction1 = function{ "
                              "densfunction1patch((x-8-povstream_densfield1_shift)/33, "
                              "(z-8-povstream_densfield1_shift)/18, (y+1-povstream_densfield1_shift)/52) "
                              "* (x>=9)*(x<40)*(z>=9)*(z<25)*(y>=0)*(y<50) }"))
      << inc;
  EXPECT_TRUE(contains(inc, "33x18x52 voxels")) << inc;
  EXPECT_TRUE(contains_tokens(inc, "#if (densfield1_interpolation > 1)")) << inc;
  EXPECT_FALSE(contains(inc, "--")) << "POV-Ray reads x--1-s as x-(-1-s):\n" << inc;
  // Without interpolation: the report's text, no shift, and any interpolation is refused.
  df.interpolation = 0;
  const std::string plain = densfield_inc_seamless(df);
  EXPECT_FALSE(contains(plain, "povstream_densfield1_shift")) << plain;
  EXPECT_TRUE(contains_tokens(plain, "#if (densfield1_interpolation > 0)")) << plain;
}

// Tricubic: the df3 codes of fmin..fmax are 0..T (the headroom, df3.hpp), so every patch term is
// multiplied by the decode factor M/T from the same function the quantizer uses; trilinear has none.
TEST(Sdl, TricubicAccessFunctionDecodesTheHeadroom) {
  auto df = test::listing7_densfield(1);  // cells <10,10,1> to <40,25,50>, 4-byte voxels
  df.interpolation = 2;
  const auto f = densfield_decode_factor(df.precision, 2);
  const std::string factor = "(" + std::to_string(f.max_code) + "/" + std::to_string(f.top_code) + ")";
  const std::string inc = densfield_inc_seamless(df);
  EXPECT_TRUE(contains_tokens(inc,
                              "#declare densfunction1 = function{ "
                              "densfunction1patch((x-7-povstream_densfield1_shift)/35, "
                              "(z-7-povstream_densfield1_shift)/20, (y+2-povstream_densfield1_shift)/54) "
                              "* (x>=9)*(x<40)*(z>=9)*(z<25)*(y>=0)*(y<50) * " +
                                  factor + " }"))
      << inc;
  EXPECT_TRUE(contains(inc, "Tricubic headroom: fmax is code " + std::to_string(f.top_code))) << inc;
  // Layout patches: each patch term carries it, so every process function is in 0..1 too.
  const std::vector<config::CellBox> boxes{test::cells({10, 10, 1}, {25, 25, 50}),
                                           test::cells({26, 10, 1}, {40, 25, 50})};
  const std::string patches = densfield_inc_patches(df, 2, boxes);
  std::size_t n = 0;
  for (auto at = patches.find(factor); at != std::string::npos; at = patches.find(factor, at + 1)) ++n;
  EXPECT_EQ(n, 2u) << patches;
  // Trilinear and none: no factor.
  for (int i : {0, 1}) {
    df.interpolation = i;
    EXPECT_FALSE(contains(densfield_inc_seamless(df), "/" + std::to_string(f.top_code))) << i;
    EXPECT_FALSE(contains(densfield_inc_seamless(df), "headroom")) << i;
  }
}

TEST(Sdl, SeamlessSection) {
  const auto cfg = test::listing4_config(config::Layout::Seamless);
  const std::string s = densfield_section(cfg, cfg.densfields[0]);
  EXPECT_TRUE(contains_tokens(s, "#include concat(\"dat/DensField0.inc\")")) << s;
  EXPECT_TRUE(contains_tokens(s, "#declare densfield0 = function{ densfunction0(x,y,z) }")) << s;
  EXPECT_TRUE(contains_tokens(s, "#declare FIELD_VELOCITY0=function{ 0 + (densfunction0(x,y,z))*0.017 }"))
      << s;
}

TEST(Sdl, PatchesSectionIncludesTheFramesFile) {
  const auto cfg = test::listing4_config(config::Layout::Patches);
  const std::string s = densfield_section(cfg, cfg.densfields[0]);
  EXPECT_TRUE(contains_tokens(
      s,
      "#if (!file_exists(concat(\"dat/DensField0_\", str(timestep,0,0), \".inc\"))) #error "
      "concat(\"povstream: "
      "DensField 0 (FIELD_VELOCITY): frame \", str(timestep,0,0), \" is not available, missing file "
      "dat/DensField0_\", str(timestep,0,0), \".inc\\n\") #end "
      "#include concat(\"dat/DensField0_\", str(timestep,0,0), \".inc\") "
      "#declare densfield0 = function{ densfunction0(x,y,z) }"))
      << s;
  EXPECT_FALSE(contains(s, "process")) << s;
  EXPECT_TRUE(contains_tokens(s, "0 + (densfunction0(x,y,z))*0.017")) << s;
}

TEST(Sdl, PatchesFrameIncludeSumsProcesses) {
  const auto df = test::listing4_densfield();
  ProcessPatches pm;
  pm[0] = {test::cells({1, 1, 25}, {25, 50, 25})};
  pm[1] = {test::cells({26, 1, 25}, {50, 20, 25}), test::cells({26, 21, 25}, {50, 50, 25})};
  pm[2] = {};  // a rank without a part of this DensField
  const std::string inc = densfield_frame_inc(df, pm, 7);
  EXPECT_TRUE(contains(inc, "frame 7")) << inc;
  EXPECT_TRUE(contains_tokens(inc, "#declare densfunction0process0 = function{ densfunction0process0patch0("))
      << inc;
  EXPECT_TRUE(contains_tokens(inc, "#declare densfunction0process1 = function{ densfunction0process1patch0("))
      << inc;
  EXPECT_TRUE(contains_tokens(
      inc, "#declare densfunction0 = function{ densfunction0process0(x,y,z)+densfunction0process1(x,y,z) }"))
      << inc;
  EXPECT_FALSE(contains(inc, "process2")) << inc;
  EXPECT_FALSE(contains(inc, "dat/2/")) << inc;
  // no patch at all: the field is 0 (and the include exists, so the frame renders)
  EXPECT_TRUE(contains_tokens(densfield_frame_inc(df, {}, 7), "#declare densfunction0 = function{ 0 }"));
}

TEST(Sdl, DefaultVisualizationWithoutVisType) {
  auto cfg = test::listing4_config(config::Layout::Seamless);
  cfg.densfields[0].povvistype.reset();
  const std::string s = densfield_section(cfg, cfg.densfields[0]);
  EXPECT_TRUE(contains_tokens(s,
                              "box{<0, 24, 0> + 1e-6, <50, 25, 50> - 1e-6 texture { pigment { rgbt 1 } } "
                              "interior { media { emission 1 density { function { densfield0(x,y,z) } "
                              "color_map { [0 rgb 0] [0.33 rgb <0,0,1>] [1 rgb <1,0,0>] } } } } hollow }"))
      << s;
}

TEST(Sdl, VisTypeModifiers) {
  auto cfg = test::listing4_config(config::Layout::Seamless);
  config::VisType vt;
  vt.id = 1;
  vt.texture = "DMFWood6";
  vt.interior = "MineralOilInt";
  vt.macro = "DensityInterior";
  vt.hollow = true;
  vt.no_shadow = true;
  vt.photons = config::Photons{true, true, true, false};  // collect, target, reflection, refraction
  cfg.vistypes[1] = vt;
  cfg.densfields[0].povvistype = 1;
  const std::string s = densfield_section(cfg, cfg.densfields[0]);
  EXPECT_TRUE(contains_tokens(
      s,
      "box{<0, 24, 0> + 1e-6, <50, 25, 50> - 1e-6 texture { DMFWood6 } interior { MineralOilInt } "
      "DensityInterior(densfield0) hollow no_shadow #if ( povstream_photons ) "
      "photons { target reflection on refraction off collect on } #end }"))
      << s;
  // text that already is a texture/interior block stays as it is
  cfg.vistypes[1].texture = "texture { pigment { rgb 1 } }";
  cfg.vistypes[1].interior = "interior{ ior 1.33 }";
  cfg.vistypes[1].photons = config::Photons{};
  const std::string t = densfield_section(cfg, cfg.densfields[0]);
  EXPECT_TRUE(contains_tokens(
      t, "<50, 25, 50> - 1e-6 texture { pigment { rgb 1 } } interior{ ior 1.33 } DensityInterior"))
      << t;
  EXPECT_TRUE(contains_tokens(t, "photons { reflection off refraction off collect off }")) << t;
}

TEST(Sdl, UndefinedVisTypeFallsBackToDefault) {
  auto cfg = test::listing4_config(config::Layout::Seamless);
  cfg.densfields[0].povvistype = 99;
  const std::string s = densfield_section(cfg, cfg.densfields[0]);
  EXPECT_TRUE(contains(s, "povvistype 99 is not defined")) << s;
  EXPECT_TRUE(contains_tokens(s, "emission 1")) << s;
}

TEST(Sdl, GlobalsIncStructure) {
  auto cfg = test::listings4and7_config(config::Layout::Patches);
  cfg.resources.insert(cfg.resources.begin(), test::standard_resource("textures.inc"));
  cfg.resources.push_back(test::user_resource("examples/povray/resources/Textures.dat", 1));
  const std::string g = globals_inc(cfg);
  // the header documents both layouts
  EXPECT_TRUE(contains(g, "seamless (default)")) << g;
  EXPECT_TRUE(contains(g, "patches (the report's)")) << g;
  EXPECT_TRUE(contains(g, "layout of this output is `patches`")) << g;
  const auto tokens = test::join(test::sdl_tokens(g));
  // timestep and povstream_photons first, then resources in order, then the DensFields in order
  EXPECT_EQ(
      tokens.rfind(
          "#ifndef ( timestep ) #declare timestep = frame_number ; #end "
          "#ifndef ( povstream_photons ) #declare povstream_photons = 1 ; #end #include \"textures.inc\" "
          "#include \"res/resource0.inc\" #include \"res/resource1.inc\" ",
          0),
      0u)
      << tokens;
  const auto d0 = g.find("densfield 0 from"), d1 = g.find("densfield 1 from");
  EXPECT_NE(d0, std::string::npos);
  EXPECT_NE(d1, std::string::npos);
  EXPECT_LT(d0, d1);
  EXPECT_TRUE(contains(g, "#declare FIELD_VELOCITY0=function{")) << g;
  EXPECT_TRUE(contains(g, "#declare FIELD_DENS1=function{")) << g;
  // seamless says so
  cfg.layout = config::Layout::Seamless;
  EXPECT_TRUE(contains(globals_inc(cfg), "layout of this output is `seamless`"));
}

TEST(Sdl, AppendedResourcesComeLast) {
  auto cfg = test::listings4and7_config(config::Layout::Seamless);
  auto iso = test::user_resource("isosurface.inc", 1);
  iso.append = true;
  cfg.resources.push_back(iso);
  auto colors = test::standard_resource("colors.inc");
  colors.append = true;
  cfg.resources.push_back(colors);
  const std::string g = globals_inc(cfg);
  const auto first = g.find("#include \"res/resource0.inc\""), fields = g.find("#declare FIELD_DENS1=");
  const auto appended = g.find("#include \"res/resource1.inc\""), last = g.find("#include \"colors.inc\"");
  ASSERT_NE(first, std::string::npos) << g;
  ASSERT_NE(appended, std::string::npos) << g;
  ASSERT_NE(last, std::string::npos) << g;
  EXPECT_LT(first, fields);
  EXPECT_LT(fields, appended);
  EXPECT_LT(appended, last);
}

TEST(Sdl, GlobalsWithoutDensFields) {
  config::PovrayConfig cfg;
  const std::string g = globals_inc(cfg);
  EXPECT_TRUE(contains_tokens(g, "#ifndef (timestep) #declare timestep = frame_number; #end")) << g;
  EXPECT_FALSE(contains(g, "density fields..")) << g;
}

TEST(Sdl, CameraOfListing1) {
  config::Camera cam;
  cam.id = 0;
  cam.position = {-25, -25, 75};
  cam.look_at = {25, 25, 25};
  config::PointLight pl;
  pl.position = {-25, -25, 75};
  pl.color = {1, 1, 1};
  cam.point_lights.push_back(pl);
  config::AreaLight al;
  al.position = {10, 1, 40};
  al.lowerleft = {15, 0, 0};
  al.topright = {0, 0, 15};
  al.sample_x = 1;
  al.sample_y = 1;
  al.fade_distance = 120;
  al.fade_power = 1;
  al.color = {1, 0.5, 0.25};
  cam.area_lights.push_back(al);
  config::PovrayConfig cfg;
  cfg.cameras.push_back(cam);
  const std::string c = camera_pov(cfg, cam);
  const auto tokens = test::join(test::sdl_tokens(c));
  EXPECT_EQ(tokens.rfind("#version 3.7 ; global_settings { assumed_gamma 1.0 } #include \"Globals.inc\"", 0),
            0u)
      << c;
  EXPECT_TRUE(contains_tokens(c,
                              "#declare povstream_camera_look_at = <25, 25, 25>; "
                              "camera{ location <-25, 75, -25> right x*image_width/image_height "
                              "look_at povstream_camera_look_at }"))
      << c;
  // a point light, an area light when the render asks for them (tests/scene/area_lights_test.cpp)
  EXPECT_TRUE(
      contains_tokens(c, "light_source{ <-25, 75, -25> color rgb <1, 1, 1> #if (povstream_area_lights > 0)"))
      << c;
  // the rectangle's axes are directions: swapped like points, not shifted
  EXPECT_TRUE(contains_tokens(c,
                              "light_source{ <10, 40, 1> color rgb <1, 0.5, 0.25> "
                              "area_light <15, 0, 0>, <0, 15, 0>, 1, 1 fade_distance 120 fade_power 1 }"))
      << c;
  cam.sky = config::Vec3{0, 1, 0};
  cam.angle = 50;
  EXPECT_TRUE(contains_tokens(camera_pov(cfg, cam),
                              "right x*image_width/image_height sky <0, 0, 1> angle 50 "
                              "look_at povstream_camera_look_at"));
}

}  // namespace
}  // namespace povstream::scene
