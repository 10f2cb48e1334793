// A camera that follows an object (`lookAt object<id>_position;`, report Sec. 4): typed by the config,
// written into Cam<N>.pov, and rendered by the real POV-Ray with the object's declaration from an include.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "povstream/config/parameter_file.hpp"
#include "povstream/config/povray_config.hpp"
#include "povstream/scene/scene_writer.hpp"

using namespace povstream;

namespace {

config::PovrayConfig load(const std::string& camera) {
  const auto file = config::ParameterFile::parse("povray {\n  camera {\n" + camera + "\n  }\n}\n", "c.prm");
  config::Domain d;
  d.cells = {40, 20, 10};
  return config::load_povray(file, d);
}

}  // namespace

TEST(CameraFollow, LookAtAnObjectsPosition) {
  const auto c = load("    position L <1,2,3>;\n    lookAt object17_position;");
  ASSERT_EQ(c.cameras.size(), 1u);
  ASSERT_TRUE(c.cameras[0].follow.has_value());
  EXPECT_EQ(*c.cameras[0].follow, 17u);
  EXPECT_EQ(c.cameras[0].look_at, (config::Vec3{20, 10, 5}));  // the domain's centre until it is known
  const std::string pov = scene::camera_pov(c, c.cameras[0]);
  // POV-Ray's <x, z, y> for the fallback; the declaration from dat/Objects_<frame>.inc when it exists.
  EXPECT_NE(
      pov.find(
          "#ifdef (object17_position)\n   #declare povstream_camera_look_at = object17_position;\n#else\n"
          "   #declare povstream_camera_look_at = <20, 5, 10>;\n#end\n"),
      std::string::npos)
      << pov;
  EXPECT_LT(pov.find("#include \"Globals.inc\""), pov.find("= object17_position;"));
  EXPECT_NE(pov.find("   look_at povstream_camera_look_at\n"), std::string::npos);

  const auto fixed = load("    position L <1,2,3>;\n    lookAt L <4,5,6>;");
  EXPECT_FALSE(fixed.cameras[0].follow.has_value());
  EXPECT_NE(scene::camera_pov(fixed, fixed.cameras[0]).find("#declare povstream_camera_look_at = <4, 6, 5>;\n"), std::string::npos);
}

// Any uint64 id: its digits, exactly (2^53 + 1 is not 2^53); beyond 2^64 - 1 an error that says so.
TEST(CameraFollow, AnyUint64IdAndNoLarger) {
  for (const std::uint64_t id : {(1ull << 53) + 1, (1ull << 63) | 5, ~0ull}) {
    const auto c = load("    position L <1,2,3>;\n    lookAt object" + std::to_string(id) + "_position;");
    ASSERT_TRUE(c.cameras[0].follow.has_value());
    EXPECT_EQ(*c.cameras[0].follow, id);
    EXPECT_NE(
        scene::camera_pov(c, c.cameras[0]).find("   #declare povstream_camera_look_at = object" + std::to_string(id) + "_position;\n"),
        std::string::npos);
  }
  try {
    load("    position L <1,2,3>;\n    lookAt object18446744073709551616_position;");
    ADD_FAILURE() << "an id beyond 2^64 - 1 accepted";
  } catch (const config::ConfigError& e) {
    EXPECT_EQ(e.where().line, 4);
    EXPECT_NE(e.message().find("object ids go up to 18446744073709551615 (2^64 - 1)"), std::string::npos)
        << e.message();
  }
}

TEST(CameraFollow, OtherNamesAreErrors) {
  for (const char* bad : {"lookAt object_position;", "lookAt objectX_position;", "lookAt Object1_position;",
                          "lookAt object1_rotation;", "lookAt camera1_position;"}) {
    try {
      load(std::string("    position L <1,2,3>;\n    ") + bad);
      ADD_FAILURE() << bad << " accepted";
    } catch (const config::ConfigError& e) {
      EXPECT_EQ(e.where().line, 4) << bad;
    }
  }
}

// The real POV-Ray: the camera looks at object 1, declared by an include standing in for
// dat/Objects_<frame>.inc; a white sphere there lands in the middle of the picture wherever it is.
TEST(CameraFollow, PovRayLooksAtTheObject) {
  if (std::string(POVRAY_EXECUTABLE).empty()) GTEST_SKIP() << "no povray";
  const auto c = load("    position L <1,2,3>;\n    lookAt object1_position;\n    angle 20;");
  const auto dir =
      std::filesystem::temp_directory_path() / ("povstream-follow-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  {
    std::ofstream g(dir / "Globals.inc");
    // Solver <30, 15, 8> is POV-Ray <30, 8, 15>; the camera stands at POV-Ray <1, 3, 2>.
    g << "#declare object1_position = <30, 8, 15>;\n"
         "sphere { object1_position, 0.8 pigment { rgb 1 } finish { ambient 1 diffuse 0 } }\n";
    std::ofstream cam(dir / "Cam0.pov");
    cam << scene::camera_pov(c, c.cameras[0]);
  }
  const std::string cmd = "cd '" + dir.string() + "' && '" + POVRAY_EXECUTABLE +
                          "' +ICam0.pov +Oframe.ppm +FP +W41 +H31 -D -GA +A0.0 > povray.log 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream in(dir / "frame.ppm", std::ios::binary);
  // P6 header: magic, width, height, maxval; POV-Ray writes `# ...` comment lines in between.
  auto token = [&] {
    std::string t;
    while (in >> t && t[0] == '#') std::getline(in, t);
    return t;
  };
  const std::string magic = token();
  const int w = std::stoi(token()), h = std::stoi(token());
  token();
  in.get();
  ASSERT_EQ(magic, "P6");
  std::string px(std::size_t(w) * h * 3, '\0');
  in.read(px.data(), std::streamsize(px.size()));
  auto bright = [&](int x, int y) {
    return static_cast<unsigned char>(px[3 * (std::size_t(y) * w + x)]) > 200;
  };
  EXPECT_TRUE(bright(w / 2, h / 2));  // the object in the centre
  EXPECT_FALSE(bright(2, 2));         // background in the corners
  EXPECT_FALSE(bright(w - 3, h - 3));
  if (!HasFailure()) std::filesystem::remove_all(dir);
}
