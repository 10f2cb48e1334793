// The CellField stage on frames of wire-encoded masks from several ranks: it stitches them (layout
// seamless: boxes merge across rank borders), writes the frame's include (layout patches: one per rank),
// refuses what does not fit with a reason, and the real POV-Ray renders an old frame with its own cells
// after a newer frame changed them (Globals.inc selects the include by timestep).
#include "povstream/server/stages/cellfield_stage.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "povstream/scene/atomic_file.hpp"
#include "povstream/scene/cellfield.hpp"
#include "povstream/scene/scene_writer.hpp"
#include "povstream/test/files.hpp"
#include "povstream/test/temp_dir.hpp"
#include "povstream/wire/cell_mask.hpp"

namespace fs = std::filesystem;

namespace povstream::server {
using povstream::test::slurp;
using povstream::test::TempDir;

namespace {

config::CellBox cbox(std::array<int, 3> lo, std::array<int, 3> hi) {
  config::CellBox b;
  b.lo = lo;
  b.hi = hi;
  return b;
}

const config::CellBox kBox = cbox({1, 1, 1}, {20, 16, 8});

RunConfig run_config(config::Layout layout) {
  RunConfig run;
  run.povray.layout = layout;
  config::CellFieldSpec cf;
  cf.box = kBox;
  config::CellFlagSpec solid, wall;
  solid.value = 256;
  wall.value = 512;
  wall.wireframe = true;
  cf.flags = {solid, wall};
  run.povray.cellfields = {cf};
  config::Camera cam;
  cam.position = {-6, -8, 30};
  cam.look_at = {10, 8, 2};
  cam.point_lights.push_back({{-20, -30, 60}, {1, 1, 1}});
  run.povray.cameras = {cam};
  return run;
}

// Flag 0: a block that straddles the ranks' border x = 10 | 11, and a second one in frame 2.
// Flag 1: a wall at y = 16.
std::vector<std::uint8_t> mask_of(int flag, int frame) {
  std::vector<std::uint8_t> m(std::size_t(kBox.cells()), 0);
  const auto s = kBox.size();
  for (int z = 1; z <= 8; ++z)
    for (int y = 1; y <= 16; ++y)
      for (int x = 1; x <= 20; ++x) {
        bool on = false;
        if (flag == 0) {
          on = x >= 5 && x <= 15 && y >= 4 && y <= 9 && z <= 5;
          if (frame == 2) on = on || (x >= 2 && x <= 4 && y >= 12 && y <= 14 && z <= 8);
        } else {
          on = y == 16 && z <= 3;
        }
        m[(std::size_t(z - 1) * s[1] + (y - 1)) * s[0] + (x - 1)] = on;
      }
  return m;
}

std::vector<std::uint8_t> sub_mask(const std::vector<std::uint8_t>& m, const config::CellBox& p) {
  std::vector<std::uint8_t> out;
  const auto s = kBox.size();
  for (int z = p.lo[2]; z <= p.hi[2]; ++z)
    for (int y = p.lo[1]; y <= p.hi[1]; ++y)
      for (int x = p.lo[0]; x <= p.hi[0]; ++x)
        out.push_back(m[(std::size_t(z - 1) * s[1] + (y - 1)) * s[0] + (x - 1)]);
  return out;
}

Payload payload(int rank, int item, int sub, const config::CellBox& b,
                const std::vector<std::uint8_t>& mask) {
  Payload p;
  p.rank = rank;
  p.kind = PayloadKind::CellField;
  p.item = item;
  p.sub = sub;
  p.type = ValueType::UInt8;
  p.box = b;
  std::vector<std::uint8_t> bytes;
  p.encoding = wire::encode_cell_mask(mask.data(), mask.size(), bytes);
  p.bulk = std::make_shared<zmq::message_t>(bytes.data(), bytes.size());
  return p;
}

const config::CellBox kRank0 = cbox({1, 1, 1}, {10, 16, 8}), kRank1 = cbox({11, 1, 1}, {20, 16, 8});

CompleteFrame frame_of(int frame) {
  CompleteFrame f;
  f.frame = frame;
  f.step = 10 * frame;
  auto& v = f.payloads[PayloadKind::CellField];
  for (int flag = 0; flag < 2; ++flag) {
    const auto m = mask_of(flag, frame);
    v.push_back(payload(0, 0, flag, kRank0, sub_mask(m, kRank0)));
    v.push_back(payload(1, 0, flag, kRank1, sub_mask(m, kRank1)));
  }
  return f;
}

TEST(CellFieldStage, StitchesTheRanksMasksAndMergesAcrossTheirBorder) {
  TempDir dir;
  const RunConfig run = run_config(config::Layout::Seamless);
  const stages::CellFieldStage stage;
  WrittenFrame w;
  stage.write(run, frame_of(1), dir.path().string(), w);
  EXPECT_TRUE(w.problems.empty()) << w.problems.front();
  ASSERT_EQ(w.files, std::vector<std::string>{"dat/CellField0_1.inc"});
  const std::string inc = slurp(dir.path() / "dat/CellField0_1.inc");
  // The block x 5..15 straddles both ranks and is one box: <4,0,3> to <15,5,9> in POV-Ray <x,z,y>.
  EXPECT_NE(inc.find("object {\nbox{<4,0,3>,<15,5,9>}"), std::string::npos) << inc;
  // The same text as the builder gives for the whole mask at once.
  for (int flag = 0; flag < 2; ++flag) {
    const auto m = mask_of(flag, 1);
    const auto& cf = run.povray.cellfields[0];
    const auto g =
        scene::build_cell_geometry(m.data(), kBox, scene::cell_build_options(run.povray, cf, flag));
    EXPECT_NE(inc.find(scene::cellfield_frame_inc(cf, flag, g, m.data(), kBox)), std::string::npos);
  }
  EXPECT_NE(inc.find("cylinder{"), std::string::npos);  // flag 1's wireframe
}

TEST(CellFieldStage, RefusesWhatDoesNotFitWithAReason) {
  TempDir dir;
  const RunConfig run = run_config(config::Layout::Seamless);
  const std::vector<std::uint8_t> m(std::size_t(kRank0.cells()), 1);
  CompleteFrame f;
  f.frame = 5;
  auto& v = f.payloads[PayloadKind::CellField];
  v.push_back(payload(0, 3, 0, kRank0, m));  // no CellField 3
  v.push_back(payload(0, 0, 2, kRank0, m));  // no flag 2
  Payload floats = payload(0, 0, 0, kRank0, m);
  floats.type = ValueType::Float32;
  v.push_back(floats);
  v.push_back(payload(0, 0, 0, cbox({15, 1, 1}, {24, 16, 8}), m));  // outside the box
  Payload bad = payload(1, 0, 1, kRank1, m);
  bad.bulk = std::make_shared<zmq::message_t>(3);  // not a mask of that box
  std::memset(bad.bulk->data(), 0xff, 3);
  v.push_back(bad);
  WrittenFrame w;
  stages::CellFieldStage().write(run, f, dir.path().string(), w);
  ASSERT_EQ(w.problems.size(), 5u + 2u);  // five refused, and neither flag fully arrived
  EXPECT_NE(w.problems[0].find("CellField 3, the configuration has 1"), std::string::npos) << w.problems[0];
  EXPECT_NE(w.problems[1].find("flag 2, CellField 0 has 2 flags"), std::string::npos) << w.problems[1];
  EXPECT_NE(w.problems[2].find("float32"), std::string::npos) << w.problems[2];
  EXPECT_NE(w.problems[3].find("outside the CellField box"), std::string::npos) << w.problems[3];
  EXPECT_NE(w.problems[4].find("rank 1 sent CellField 0 flag 1 patch"), std::string::npos) << w.problems[4];
  EXPECT_NE(w.problems[5].find("0 of 2560 cells arrived"), std::string::npos) << w.problems[5];
  // The frame's include exists anyway (Globals.inc includes it): without cells.
  const std::string inc = slurp(dir.path() / "dat/CellField0_5.inc");
  EXPECT_EQ(inc.find("box{"), std::string::npos) << inc;
}

TEST(CellFieldStage, PatchesLayoutWritesOneIncludePerRank) {
  TempDir dir;
  const RunConfig run = run_config(config::Layout::Patches);
  WrittenFrame w;
  stages::CellFieldStage().write(run, frame_of(1), dir.path().string(), w);
  EXPECT_TRUE(w.problems.empty());
  const std::vector<std::string> expect{"dat/0/CellField0_1.inc", "dat/1/CellField0_1.inc",
                                        "dat/CellField0_1.inc"};
  EXPECT_EQ(w.files, expect);
  const std::string top = slurp(dir.path() / "dat/CellField0_1.inc");
  EXPECT_NE(top.find("#include \"dat/0/CellField0_1.inc\""), std::string::npos) << top;
  EXPECT_NE(top.find("#include \"dat/1/CellField0_1.inc\""), std::string::npos) << top;
  // Each rank's boxes stop at its border (x 5..10 in rank 0, 11..15 in rank 1).
  EXPECT_NE(slurp(dir.path() / "dat/0/CellField0_1.inc").find("box{<4,0,3>,<10,5,9>}"), std::string::npos);
  EXPECT_NE(slurp(dir.path() / "dat/1/CellField0_1.inc").find("box{<10,0,3>,<15,5,9>}"), std::string::npos);
}

struct Picture {
  int exit_code = -1;
  std::string log, ppm;
};

Picture render(const fs::path& dir, int timestep) {
  const std::string out = "frame" + std::to_string(timestep) + ".ppm";
  const std::string cmd =
      "cd '" + dir.string() + "' && '" + std::string(POVRAY_EXECUTABLE) + "' -D +ICam0.pov +O" + out +
      " +FP +W120 +H90 -A Declare=timestep=" + std::to_string(timestep) + " > povray.log 2>&1 < /dev/null";
  const int status = std::system(cmd.c_str());
  Picture p;
  p.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  p.log = slurp(dir / "povray.log");
  // The pixels only: the header carries the render date.
  const std::string ppm = slurp(dir / out);
  const auto at = ppm.find("\n255\n");
  if (at != std::string::npos) p.ppm = ppm.substr(at + 5);
  return p;
}

// Both layouts: frames 1 and 2 written, then frame 1 rendered again is the same picture as before frame 2
// was written, and frame 2 (one more block) is another picture.
TEST(CellFieldStage, AnOldFrameRendersWithItsOwnCellsAfterANewerOne) {
  for (auto layout : {config::Layout::Seamless, config::Layout::Patches}) {
    TempDir dir;
    const RunConfig run = run_config(layout);
    const stages::CellFieldStage stage;
    scene::write_text_atomic(dir.path().string(), "Globals.inc",
                             scene::compose_globals_inc(run.povray, {stage.globals_section(run)}));
    scene::write_text_atomic(dir.path().string(), "Cam0.pov",
                             scene::camera_pov(run.povray, run.povray.cameras[0]));
    WrittenFrame w1, w2;
    stage.write(run, frame_of(1), dir.path().string(), w1);
    const Picture before = render(dir.path(), 1);
    ASSERT_EQ(before.exit_code, 0) << before.log;
    stage.write(run, frame_of(2), dir.path().string(), w2);
    const Picture again = render(dir.path(), 1), newer = render(dir.path(), 2);
    ASSERT_EQ(again.exit_code, 0) << again.log;
    ASSERT_EQ(newer.exit_code, 0) << newer.log;
    ASSERT_EQ(before.ppm.size(), 120u * 90u * 3u);
    EXPECT_NE(before.ppm, std::string(before.ppm.size(), '\0')) << "a black picture";
    EXPECT_TRUE(before.ppm == again.ppm) << "frame 1 changed after frame 2 was written";
    EXPECT_FALSE(before.ppm == newer.ppm) << "frame 2 looks like frame 1";
    // A frame that was never written stops POV-Ray with a message naming the file.
    const Picture missing = render(dir.path(), 7);
    EXPECT_NE(missing.exit_code, 0);
    EXPECT_NE(missing.log.find("CellField 0: frame 7 is not available"), std::string::npos) << missing.log;
  }
}

}  // namespace
}  // namespace povstream::server
