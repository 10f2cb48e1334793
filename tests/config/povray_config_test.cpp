// The typed povray block: keys, cameras, resources, vis types, DensFields, the domain block, and the
// errors and warnings of each.
#include "povstream/config/povray_config.hpp"

#include <gtest/gtest.h>

#include "povstream/config/endpoint.hpp"
#include "test_support.hpp"

namespace povstream::config::test {
namespace {

bool has_substring(const std::vector<std::string>& v, const std::string& s) {
  for (const auto& x : v)
    if (x.find(s) != std::string::npos) return true;
  return false;
}

// A povray block around `body`, which starts on line 2, column 3.
std::string pov(const std::string& body) {
  return "povray {\n  " + body + "\n}\n";
}

TEST(CellBox, IntersectContainsStr) {
  const CellBox a{{1, 1, 1}, {10, 10, 10}};
  const CellBox b{{5, 8, -3}, {20, 9, 4}};
  const CellBox i = a.intersect(b);
  EXPECT_EQ(i, (CellBox{{5, 8, 1}, {10, 9, 4}}));
  EXPECT_EQ(i.cells(), 6 * 2 * 4);
  EXPECT_TRUE(a.contains(i));
  EXPECT_FALSE(a.contains(b));
  EXPECT_TRUE(a.contains(a));
  const CellBox far{{11, 1, 1}, {12, 2, 2}};
  EXPECT_TRUE(a.intersect(far).empty());
  EXPECT_EQ(a.intersect(far).cells(), 0);
  EXPECT_TRUE(a.contains(CellBox{}));  // the empty box lies in every box
  EXPECT_FALSE(CellBox{}.contains(a));
  EXPECT_EQ(a.str(), "<1,1,1> to <10,10,10>");
}

TEST(PovrayConfig, Defaults) {
  const auto c = load("povray { }");
  EXPECT_EQ(c.spacing, 1);
  EXPECT_EQ(c.queue_policy, QueuePolicy::Drop);
  EXPECT_EQ(c.layout, Layout::Seamless);
  EXPECT_DOUBLE_EQ(c.queue_mb, 256);
  EXPECT_DOUBLE_EQ(c.heartbeat_s, 1);
  EXPECT_DOUBLE_EQ(c.server_timeout_s, 5);
  EXPECT_TRUE(c.server.empty());
  EXPECT_TRUE(c.densfields.empty() && c.cameras.empty() && c.resources.empty() && c.vistypes.empty());
  EXPECT_TRUE(c.warnings.empty());
}

TEST(PovrayConfig, ServerIsWrittenWithoutSlashes) {
  // waLBerla cuts lines at "//": the file writes TRANSPORT:ADDRESS and povstream adds the "//".
  EXPECT_EQ(load(pov("server tcp:127.0.0.1:5555;")).server, "tcp://127.0.0.1:5555");
  EXPECT_EQ(load(pov("server tcp:*:5555;")).server, "tcp://*:5555");
  EXPECT_EQ(load(pov("server ipc:/tmp/povstream.sock;")).server, "ipc:///tmp/povstream.sock");
  EXPECT_EQ(load(pov("server inproc:render;")).server, "inproc://render");
  const auto bad = load_error(pov("server tcp;"));
  EXPECT_EQ(at(bad), "2:10");
  EXPECT_NE(bad.message().find("in 'server': expected a ZeroMQ endpoint"), std::string::npos);
  EXPECT_NE(load_error(pov("server TCP:host:1;")).message().find("found 'TCP:host:1'"), std::string::npos);
}

TEST(NormalizeEndpoint, BothFormsAndTheProblems) {
  EXPECT_EQ(normalize_endpoint("tcp:host:5555").endpoint, "tcp://host:5555");
  EXPECT_EQ(normalize_endpoint("tcp://host:5555").endpoint, "tcp://host:5555");
  EXPECT_EQ(normalize_endpoint("ipc:///tmp/s").endpoint, "ipc:///tmp/s");
  EXPECT_EQ(normalize_endpoint("ipc:sock").endpoint, "ipc://sock");
  for (const char* t : {"pgm", "epgm", "ws", "wss", "vmci"})
    EXPECT_EQ(normalize_endpoint(std::string(t) + ":x").endpoint, std::string(t) + "://x");
  EXPECT_EQ(normalize_endpoint("localhost:5555").problem, "'localhost:5555' is not a ZeroMQ endpoint");
  EXPECT_EQ(normalize_endpoint("tcp:").problem, "'tcp:' has no address after 'tcp:'");
  EXPECT_EQ(normalize_endpoint("tcp://").problem, "'tcp://' has no address after 'tcp:'");
  EXPECT_EQ(normalize_endpoint("tcp:a b").problem, "'tcp:a b' has a blank in its address");
  EXPECT_TRUE(normalize_endpoint("").endpoint.empty());
}

TEST(PovrayConfig, TopLevelKeys) {
  const auto c = load(
      "POVRAY {\n"
      "  spacing 10; filename /simdata/povray; server tcp:render:5555;\n"
      "  queue Block; Queue_MB 64.5; block_timeout 2.5; closetimeout 0; layout PATCHES;\n"
      "}\n");
  EXPECT_EQ(c.spacing, 10);
  EXPECT_EQ(c.filename, "/simdata/povray");
  EXPECT_EQ(c.server, "tcp://render:5555");
  EXPECT_EQ(c.queue_policy, QueuePolicy::Block);
  EXPECT_DOUBLE_EQ(c.queue_mb, 64.5);
  EXPECT_DOUBLE_EQ(c.block_timeout_s, 2.5);
  EXPECT_DOUBLE_EQ(c.close_timeout_s, 0);
  EXPECT_EQ(c.layout, Layout::Patches);
  EXPECT_EQ(load(pov("server \"ipc:/tmp/pov\";")).server, "ipc:///tmp/pov");
  const auto k = load(pov("heartbeat 0.25; server_timeout 2;"));
  EXPECT_DOUBLE_EQ(k.heartbeat_s, 0.25);
  EXPECT_DOUBLE_EQ(k.server_timeout_s, 2);
  EXPECT_DOUBLE_EQ(load(pov("heartbeat 0;")).heartbeat_s, 0);
}

TEST(PovrayConfig, CamerasAndLightsInOrder) {
  const auto c = load(
      "povray {\n"
      "  camera { position L <1,2,3>; look_at L <4,5,6>; sky <0,0,1>; angle 45;\n"
      "           PointLight { position L <7,8,9>; } }\n"
      "  camera { position <0.5,0,0>; LookAt L <1,0,0>;\n"
      "           area_light { position L <1,1,1>; lower_left L <2,0,0>; top_right L <0,2,0>;\n"
      "                        sample_x 4; sample_y 2; fade_distance 0.07; fade_power 2; rgb <1,0.5,0>; }\n"
      "           pointlight { position L <1,1,1>; rgb <0.2,0.2,0.2>; }\n"
      "           pointlight { position L <2,2,2>; } }\n"
      "}\n",
      cube(50, 0.01));
  ASSERT_EQ(c.cameras.size(), 2u);
  const Camera& a = c.cameras[0];
  EXPECT_EQ(a.id, 0);
  EXPECT_EQ(a.position, (Vec3{1, 2, 3}));
  EXPECT_EQ(a.look_at, (Vec3{4, 5, 6}));
  EXPECT_EQ(*a.sky, (Vec3{0, 0, 1}));
  EXPECT_DOUBLE_EQ(*a.angle, 45);
  ASSERT_EQ(a.point_lights.size(), 1u);
  EXPECT_EQ(a.point_lights[0].color, (Vec3{1, 1, 1}));  // default white
  const Camera& b = c.cameras[1];
  EXPECT_EQ(b.id, 1);
  EXPECT_EQ(at(b.where), "4:3");
  EXPECT_DOUBLE_EQ(b.position.x, 50);  // physical 0.5 / dx 0.01
  EXPECT_FALSE(b.sky.has_value());
  ASSERT_EQ(b.point_lights.size(), 2u);
  EXPECT_EQ(b.point_lights[0].color, (Vec3{0.2, 0.2, 0.2}));
  EXPECT_EQ(b.point_lights[1].position, (Vec3{2, 2, 2}));
  ASSERT_EQ(b.area_lights.size(), 1u);
  const AreaLight& l = b.area_lights[0];
  EXPECT_EQ(l.lowerleft, (Vec3{2, 0, 0}));
  EXPECT_EQ(l.topright, (Vec3{0, 2, 0}));
  EXPECT_EQ(l.sample_x, 4);
  EXPECT_EQ(l.sample_y, 2);
  EXPECT_DOUBLE_EQ(*l.fade_distance, 7);  // a length: physical, so divided by dx
  EXPECT_DOUBLE_EQ(*l.fade_power, 2);
  EXPECT_EQ(l.color, (Vec3{1, 0.5, 0}));
}

TEST(PovrayConfig, ResourcesStandardAndUserNumberedAmongUserFiles) {
  const auto c = load(
      pov("resource { file a.inc; }  resource { file \"textures.inc\"; }\n"
          "  resource { file dir/b.dat; }  resource { FILE \"colors.inc\"; }  resource { file c.dat; }"));
  ASSERT_EQ(c.resources.size(), 5u);
  EXPECT_FALSE(c.resources[0].standard);
  EXPECT_EQ(c.resources[0].index, 0);
  EXPECT_TRUE(c.resources[1].standard);
  EXPECT_EQ(c.resources[1].index, -1);
  EXPECT_EQ(c.resources[1].file, "textures.inc");
  EXPECT_EQ(c.resources[2].file, "dir/b.dat");
  EXPECT_EQ(c.resources[2].index, 1);
  EXPECT_EQ(c.resources[4].index, 2);
}

TEST(PovrayConfig, VisTypeFlagsAndVerbatimText) {
  const auto c = load(
      pov("PovVisType { id 4; texture T_Stone1 scale 2; interior interior{ ior 1.3 }; noshadow; HOLLOW;\n"
          "  photons { Target; refraction; } track false; }\n"
          "  povvistype { id 7; }"));
  ASSERT_EQ(c.vistypes.size(), 2u);
  const VisType& v = c.vistypes.at(4);
  EXPECT_EQ(v.texture, "T_Stone1 scale 2");
  EXPECT_EQ(v.interior, "interior{ ior 1.3 }");
  EXPECT_TRUE(v.no_shadow);
  EXPECT_TRUE(v.hollow);
  EXPECT_FALSE(v.track);  // explicitly off
  EXPECT_FALSE(v.force);
  ASSERT_TRUE(v.photons.has_value());
  EXPECT_TRUE(v.photons->target && v.photons->refraction);
  EXPECT_FALSE(v.photons->collect || v.photons->reflection);
  const VisType& w = c.vistypes.at(7);
  EXPECT_TRUE(w.texture.empty() && w.macro.empty());
  EXPECT_FALSE(w.photons.has_value());
}

TEST(PovrayConfig, DensFieldCellsAreClampedAndRounded) {
  const auto c = load(pov("DensField { x L 0..'domainX'; y L -3..60; z 0.245..0.255; field F1; }\n"
                          "  densfield { x L 10.4..20.6; field F2; range -1..1; precision 2; }"),
                      cube(50, 0.01));
  ASSERT_EQ(c.densfields.size(), 2u);
  const DensFieldSpec& a = c.densfields[0];
  EXPECT_EQ(a.id, 0);
  EXPECT_EQ(a.box, (CellBox{{1, 1, 25}, {50, 50, 26}}));  // z is physical: 24.5..25.5 -> 25..26
  EXPECT_DOUBLE_EQ(a.range_lo, 0);
  EXPECT_DOUBLE_EQ(a.range_hi, 1);
  EXPECT_EQ(a.precision, 1);
  EXPECT_FALSE(a.povvistype.has_value());
  const DensFieldSpec& b = c.densfields[1];
  EXPECT_EQ(b.id, 1);
  EXPECT_EQ(b.box, (CellBox{{10, 1, 1}, {21, 50, 50}}));  // missing y, z: the whole extent
  EXPECT_EQ(b.precision, 2);
  EXPECT_DOUBLE_EQ(b.range_lo, -1);
  EXPECT_EQ(c.fields(), (std::set<std::string>{"F1", "F2"}));
  // -3..60 reaches past the ghost layers: clamped, with a warning.
  EXPECT_TRUE(has_substring(c.warnings, "t.prm:2:35: warning: DensField y -3..60 reaches beyond the domain"))
      << (c.warnings.empty() ? "" : c.warnings[0]);
}

TEST(PovrayConfig, NonCubicDomain) {
  Domain d;
  d.cells = {941, 941, 45};
  const auto c = load(pov("DensField { x L 470..'domainX'; z L 0..'domainZ'/2; field FIELD_VELOCITY; }"), d);
  EXPECT_EQ(c.densfields[0].box, (CellBox{{470, 1, 1}, {941, 941, 23}}));  // 22.5 rounds up
}

TEST(PovrayConfig, CellFieldWithAnUndefinedVisTypeIsAnError) {
  const auto e = load_error(pov("CellField { x L 0..'domainX'; flag { value 256; povvistype 99; } }"));
  EXPECT_STREQ(e.what(), "t.prm:2:62: povvistype 99 is not defined by any PovVisType block (none defined)");
}

TEST(PovrayConfig, DuplicateKeyWarnsAndLastWins) {
  const auto c = load(pov("spacing 2;\n  spacing 3;"));
  EXPECT_EQ(c.spacing, 3);
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_EQ(c.warnings[0],
            "t.prm:3:3: warning: 'spacing' is given twice in povray (first at line 2); the last one wins");
}

TEST(PovrayConfig, OtherTopLevelBlocksAreIgnored) {
  const auto c =
      load("solver { povvistype 2; bogus key; }\npovray { spacing 5; }\ninner { sphere { id 1; } }");
  EXPECT_EQ(c.spacing, 5);
  EXPECT_TRUE(c.warnings.empty());
}

TEST(FindDomain, FirstSolverBlockWithDomain) {
  const auto f = ParameterFile::parse(
      "povray { domain <1,1,1>; }\n"
      "simdata { dx 1; }\n"
      "geometry { domain <64, 32, 16>; dx 0.5e-3; }\n"
      "other { domain <2,2,2>; }\n");
  const auto d = find_domain(f);
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->cells, (std::array<int, 3>{64, 32, 16}));
  EXPECT_DOUBLE_EQ(d->dx, 0.5e-3);
  EXPECT_FALSE(find_domain(ParameterFile::parse("povray { }")).has_value());
  EXPECT_DOUBLE_EQ(find_domain(ParameterFile::parse("s { domain <4,4,4>; }"))->dx, 1.0);
}

// waLBerla's own block (blockforest::createUniformBlockGridFromConfig): blocks times cellsPerBlock, or cells.
TEST(FindDomain, WalberlasDomainSetup) {
  const auto f = ParameterFile::parse(
      "Parameters { omega 1.6; }\n"
      "DomainSetup\n{\n   blocks        < 4, 2, 2 >;\n   cellsPerBlock < 16, 12, 10 >;\n   dx 0.25;\n}\n"
      "povray { spacing 5; }\n");
  const auto d = find_domain(f);
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->cells, (std::array<int, 3>{64, 24, 20}));
  EXPECT_DOUBLE_EQ(d->dx, 0.25);
  EXPECT_EQ(d->key, "blocks` times `cellsPerBlock");
  EXPECT_EQ(at(d->where), "5:18");  // cellsPerBlock
  const auto c = find_domain(ParameterFile::parse("DomainSetup { cells <31,31,31>; periodic <0,0,1>; }"));
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->cells, (std::array<int, 3>{31, 31, 31}));
  EXPECT_EQ(c->key, "cells");
  // Only waLBerla's block name counts for these keys; another block's `blocks` is no domain.
  EXPECT_FALSE(find_domain(ParameterFile::parse("mesh { blocks <2,2,2>; cellsPerBlock <8,8,8>; }")).has_value());
  EXPECT_FALSE(find_domain(ParameterFile::parse("DomainSetup { blocks <2,2,2>; }")).has_value());
  EXPECT_NE(error_of([] { find_domain(ParameterFile::parse("DomainSetup { blocks <2,0,2>; cellsPerBlock <8,8,8>; }")); })
                .message()
                .find("number of blocks"),
            std::string::npos);
}

TEST(FindDomain, RejectsBadSizes) {
  const auto e = error_of([] { find_domain(ParameterFile::parse("s {\n domain <4,4.5,4>; }")); });
  EXPECT_EQ(at(e), "2:9");
  EXPECT_EQ(e.message(),
            "in 'domain': expected a domain size <X,Y,Z> of positive whole cell counts, found '<4,4.5,4>'");
  EXPECT_NE(
      error_of([] { find_domain(ParameterFile::parse("s { domain <4,0,4>; }")); }).message().find("positive"),
      std::string::npos);
  EXPECT_NE(error_of([] { find_domain(ParameterFile::parse("s { domain <'domainX',1,1>; }")); })
                .message()
                .find("needs the domain size"),
            std::string::npos);
  EXPECT_NE(
      error_of([] { find_domain(ParameterFile::parse("s { domain <4,4,4>; dx 0; }")); }).message().find("dx"),
      std::string::npos);
}

// --- errors ------------------------------------------------------------------------------------------------

TEST(PovrayError, NoPovrayBlock) {
  const auto e = load_error("inner { sphere { id 1; } }");
  EXPECT_STREQ(e.what(), "t.prm:1:1: no 'povray' block: expected 'povray { ... }' at the top level");
}

TEST(PovrayError, TwoPovrayBlocks) {
  const auto e = load_error("povray { }\npovray { }");
  EXPECT_EQ(at(e), "2:1");
  EXPECT_NE(e.message().find("second 'povray' block (the first is at line 1)"), std::string::npos);
}

TEST(PovrayError, UnknownKeySuggestsTheClosest) {
  const auto e = load_error(pov("spacng 10;"));
  EXPECT_STREQ(e.what(), "t.prm:2:3: unknown key 'spacng' in povray; did you mean 'spacing'?");
  EXPECT_EQ(load_error(pov("camera { position L <0,0,0>; lokAt L <1,1,1>; }")).message(),
            "unknown key 'lokAt' in camera; did you mean 'lookAt'?");
  EXPECT_EQ(load_error(pov("PovVisType { id 1; no_shadw; }")).message(),
            "unknown key 'no_shadw' in PovVisType; did you mean 'no_shadow'?");
  EXPECT_EQ(load_error(pov("DensField { field F; precission 2; }")).message(),
            "unknown key 'precission' in DensField; did you mean 'precision'?");
}

TEST(PovrayError, UnknownKeyWithoutCloseMatchListsTheKnownOnes) {
  const auto e = load_error(pov("resource { path x; }"));
  EXPECT_EQ(at(e), "2:14");
  EXPECT_EQ(e.message(), "unknown key 'path' in resource (known keys: file, append)");
}

TEST(PovrayError, UnknownBlock) {
  const auto e = load_error(pov("light { }"));
  EXPECT_EQ(at(e), "2:3");
  EXPECT_EQ(e.message().rfind("unknown block 'light' in povray (known", 0), 0u);
  EXPECT_EQ(load_error(pov("camra { }")).message(),
            "unknown block 'camra' in povray; did you mean 'camera'?");
  EXPECT_EQ(load_error(pov("camera { position L <0,0,0>; lookAt L <1,1,1>; point_ligt { } }")).message(),
            "unknown block 'point_ligt' in camera; did you mean 'pointlight'?");
}

TEST(PovrayError, KeyAndBlockConfused) {
  EXPECT_EQ(load_error(pov("camera 1;")).message(),
            "'camera' is a block in povray: expected 'camera { ... }'");
  EXPECT_EQ(load_error(pov("spacing { }")).message(),
            "'spacing' is a key in povray: expected 'spacing VALUE;'");
}

TEST(PovrayError, BadTopLevelValues) {
  auto message = [](const std::string& body) { return load_error(pov(body)).message(); };
  EXPECT_EQ(message("spacing 0;"), "in 'spacing': expected an integer of at least 1, found '0'");
  EXPECT_EQ(message("spacing 2.5;"), "in 'spacing': expected an integer, found '2.5'");
  EXPECT_EQ(message("queue maybe;"), "in 'queue': expected drop or block, found 'maybe'");
  EXPECT_EQ(message("layout tiles;"), "in 'layout': expected seamless or patches, found 'tiles'");
  EXPECT_EQ(message("queue_mb 0;"), "in 'queue_mb': expected a positive number of megabytes, found '0'");
  EXPECT_EQ(message("block_timeout -1;"),
            "in 'block_timeout': expected a timeout of 0 or more seconds, found '-1'");
  EXPECT_EQ(message("heartbeat -1;"), "in 'heartbeat': expected 0 (none) to 3600 seconds, found '-1'");
  EXPECT_EQ(message("server_timeout 0;"),
            "in 'server_timeout': expected more than 0, at most 3600 seconds, found '0'");
  EXPECT_EQ(message("server localhost;"),
            "in 'server': expected a ZeroMQ endpoint, TRANSPORT:ADDRESS such as tcp:host:5555, ipc:/path or "
            "inproc:name (povstream adds the '//'; transports tcp ipc inproc pgm epgm ws wss vmci), found "
            "'localhost'");
  EXPECT_NE(message("server tcp:;").find("in 'server': expected a ZeroMQ endpoint"), std::string::npos);
  EXPECT_NE(message("server http:x;").find("found 'http:x'"), std::string::npos);
  const auto e = load_error(pov("spacing 10/0;"));
  EXPECT_EQ(at(e), "2:13");
  EXPECT_EQ(e.message(), "in 'spacing': division by zero");
}

TEST(PovrayError, CameraRequiresPositionAndLookAt) {
  const auto e = load_error(pov("camera { position L <1,1,1>; }"));
  EXPECT_EQ(at(e), "2:3");
  EXPECT_EQ(e.message(), "'camera' block without 'lookAt' (required: the point the camera looks at)");
  EXPECT_NE(load_error(pov("camera { lookAt L <1,1,1>; }")).message().find("without 'position'"),
            std::string::npos);
  const auto same = load_error(pov("camera { position L <1,1,1>; lookAt L <1,1,1>; }"));
  EXPECT_EQ(at(same), "2:39");
  EXPECT_EQ(same.message(), "camera 'lookAt' equals its 'position': no direction to look in");
  EXPECT_EQ(load_error(pov("camera { position L <1,1,1>; lookAt L <1,2>; }")).message(),
            "in 'lookAt': malformed vector: expected 3 components <x,y,z>, found 2");
  EXPECT_EQ(load_error(pov("camera { position L <0,0,0>; lookAt L <1,1,1>; angle 180; }")).message(),
            "in 'angle': expected an angle in degrees between 0 and 180, found '180'");
}

TEST(PovrayError, LightsRequireTheirVectors) {
  EXPECT_EQ(load_error(pov("camera { position L <0,0,0>; lookAt L <1,1,1>; pointlight { rgb <1,1,1>; } }"))
                .message(),
            "'pointlight' block without 'position' (required: where the light is)");
  EXPECT_NE(load_error(pov("camera { position L <0,0,0>; lookAt L <1,1,1>;\n"
                           "  arealight { position L <0,0,0>; lowerleft L <1,0,0>; } }"))
                .message()
                .find("without 'topright'"),
            std::string::npos);
  EXPECT_EQ(
      load_error(
          pov("camera { position L <0,0,0>; lookAt L <1,1,1>;\n"
              "  arealight { position L <0,0,0>; lowerleft L <1,0,0>; topright L <0,1,0>; sample_x 0; } }"))
          .message(),
      "in 'sample_x': expected an integer of at least 1, found '0'");
}

TEST(PovrayError, ResourceWithoutFile) {
  const auto e = load_error(pov("resource { }"));
  EXPECT_EQ(at(e), "2:3");
  EXPECT_EQ(e.message(), "'resource' block without 'file' (required: the file to include)");
}

TEST(PovrayError, VisTypeProblems) {
  EXPECT_EQ(load_error(pov("PovVisType { texture T; }")).message(),
            "'PovVisType' block without 'id' (required: the number objects refer to with 'povvistype')");
  const auto dup = load_error(pov("PovVisType { id 5; }\n  PovVisType {\n    id 5; }"));
  EXPECT_EQ(at(dup), "4:8");
  EXPECT_EQ(dup.message(), "duplicate PovVisType id 5 (first defined at t.prm:2:3)");
  EXPECT_EQ(load_error(pov("PovVisType { id 1; hollow maybe; }")).message(),
            "in 'hollow': expected no value (a flag such as 'hollow;') or true/false, found 'maybe'");
  EXPECT_EQ(load_error(pov("PovVisType { id 1; photons { collect; focus; } }")).message(),
            "unknown key 'focus' in photons (known keys: collect, target, reflection, refraction)");
}

TEST(PovrayError, DensFieldWithoutField) {
  const auto e = load_error(pov("DensField { x L 0..'domainX'; }"));
  EXPECT_STREQ(e.what(),
               "t.prm:2:3: 'DensField' block without 'field' (required: the solver field to write, e.g. "
               "FIELD_VELOCITY)");
}

TEST(PovrayError, DensFieldValueRangeMustIncrease) {
  const auto e = load_error(pov("DensField { field F; range 0.5..0.5; }"));
  EXPECT_EQ(at(e), "2:30");
  EXPECT_EQ(e.message(), "in 'range': expected a range fmin..fmax with fmin < fmax, found '0.5..0.5'");
  EXPECT_NE(load_error(pov("DensField { field F; range 2..1; }")).message().find("fmin < fmax"),
            std::string::npos);
}

TEST(PovrayError, DensFieldBoxEmptyAfterClamping) {
  const auto e = load_error(pov("DensField { field F;\n    z L 60..70; }"));
  EXPECT_EQ(at(e), "3:7");
  EXPECT_EQ(e.message(),
            "DensField box is empty after clamping to the domain: z 60..70 covers no cell of 1..50");
  EXPECT_NE(load_error(pov("DensField { field F; y L -5..0; }")).message().find("y -5..0 covers no cell"),
            std::string::npos);
}

TEST(PovrayError, DensFieldReversedRangeIsNamedAsSuch) {
  const auto e = load_error(pov("DensField { field F;\n    x L 5..2; }"));
  EXPECT_EQ(at(e), "3:7");
  EXPECT_STREQ(e.what(),
               "t.prm:3:7: DensField range x 5..2 is reversed (the first bound is above the second); "
               "write x L 2..5");
  // Physical values are reported in lattice units, as the box is: 0.3..0.1 with dx 0.01 is 30..10.
  EXPECT_NE(load_error(pov("DensField { field F; y 0.3..0.1; }"), cube(50, 0.01))
                .message()
                .find("y 30..10 is reversed"),
            std::string::npos);
  // Reversed even when both ends lie outside the domain: the reversal is the mistake to name.
  EXPECT_NE(load_error(pov("DensField { field F; z L 90..70; }")).message().find("z 90..70 is reversed"),
            std::string::npos);
  // A one-cell slice a..a is not reversed.
  EXPECT_EQ(load(pov("DensField { field F; z L 25..25; }")).densfields[0].box.size()[2], 1);
}

TEST(PovrayConfig, DensFieldRemembersWhichAxesTookTheWholeExtent) {
  const auto c = load(pov("DensField { field F; y L 3..4; }"));
  EXPECT_EQ(c.densfields[0].whole_axis, (std::array<bool, 3>{true, false, true}));
  EXPECT_EQ(c.densfields[0].box, (CellBox{{1, 3, 1}, {50, 4, 50}}));
}

TEST(PovrayError, DensFieldPrecision) {
  const auto e = load_error(pov("DensField { field F; precision 3; }"));
  EXPECT_EQ(at(e), "2:34");
  EXPECT_EQ(e.message(), "in 'precision': expected a precision of 1, 2 or 4 (bytes per voxel), found '3'");
  EXPECT_NO_THROW(load(pov("DensField { field F; precision 4; }")));
}

// `interpolation` says which POV-Ray interpolation the df3s are written for, and so how many cell layers
// around the box the ranks ship (clipped to the domain).
TEST(PovrayConfig, DensFieldInterpolationAndTheCellsItShips) {
  const auto c =
      load(pov("DensField { field F; x L 10..40; y L 1..25; z L 25..25; }\n"
               "  DensField { field F; x L 10..40; y L 1..25; z L 25..25; interpolation 1; }\n"
               "  DensField { field F; x L 10..40; y L 1..25; z L 49..50; interpolation 2; }"));
  ASSERT_EQ(c.densfields.size(), 3u);
  EXPECT_EQ(c.densfields[0].interpolation, 0);
  EXPECT_EQ(c.densfields[0].shipped, (CellBox{{10, 1, 25}, {40, 25, 25}}));  // nothing more
  EXPECT_EQ(c.densfields[1].interpolation, 1);
  EXPECT_EQ(c.densfields[1].halo(), 1);
  EXPECT_EQ(c.densfields[1].shipped, (CellBox{{9, 1, 24}, {41, 26, 26}}));  // y 0 is beyond the wall
  EXPECT_EQ(c.densfields[2].halo(), 2);
  EXPECT_EQ(c.densfields[2].shipped, (CellBox{{8, 1, 47}, {42, 27, 50}}));
  EXPECT_EQ(c.densfields[2].box, (CellBox{{10, 1, 49}, {40, 25, 50}}));  // the box itself is unchanged
}

TEST(PovrayError, DensFieldInterpolation) {
  const auto e = load_error(pov("DensField { field F; interpolation 3; }"));
  EXPECT_EQ(at(e), "2:38");
  EXPECT_EQ(
      e.message(),
      "in 'interpolation': expected an interpolation of 0 (none), 1 (trilinear) or 2 (tricubic), found '3'");
  EXPECT_EQ(
      load_error(pov("DensField { field F; interpolation -1; }")).message(),
      "in 'interpolation': expected an interpolation of 0 (none), 1 (trilinear) or 2 (tricubic), found '-1'");
  EXPECT_THROW(load(pov("DensField { field F; interpolation 1.5; }")), ConfigError);
  EXPECT_THROW(load(pov("DensField { field F; interpolation trilinear; }")), ConfigError);
}

// A legend is on by default when the look maps values to colours: the default look (a colour map) or a
// PovVisType with a macro; a PovVisType without one (a transparent box for an isosurface) has none.
TEST(PovrayConfig, DensFieldLegendFollowsTheLook) {
  const auto c = load(pov(
      "DensField { field FIELD_VELOCITY; }\n"
      "  DensField { field FIELD_DENS; povvistype 5; }\n"
      "  DensField { field FIELD_DENS; povvistype 6; }\n"
      "  DensField { field FIELD_DENS; povvistype 5; legend off; label \"rho\"; unit kg/m^3; }\n"
      "  PovVisType { id 5; macro BlendedDensityInterior; }\n"
      "  PovVisType { id 6; texture pigment{ rgbt 1 }; }"));
  ASSERT_EQ(c.densfields.size(), 4u);
  EXPECT_TRUE(c.densfields[0].legend);
  EXPECT_EQ(c.densfields[0].legend_label(), "|u|");
  EXPECT_TRUE(c.densfields[1].legend);
  EXPECT_EQ(c.densfields[1].legend_label(), "density");
  EXPECT_FALSE(c.densfields[2].legend);
  EXPECT_FALSE(c.densfields[3].legend);
  EXPECT_EQ(c.densfields[3].legend_label(), "rho");
  EXPECT_EQ(c.densfields[3].unit, "kg/m^3");
  EXPECT_TRUE(c.stamp);
  EXPECT_FALSE(c.dt);
  DensFieldSpec other;
  other.field = "FIELD_FILL_LEVEL";
  EXPECT_EQ(other.legend_label(), "fill level");
}

TEST(PovrayError, DensFieldLegend) {
  const auto e = load_error(pov("DensField { field F; legend maybe; }"));
  EXPECT_EQ(at(e), "2:31");
  EXPECT_EQ(e.message(), "in 'legend': expected on or off, found 'maybe'");
  const auto none = load_error(
      pov("DensField { field F; povvistype 6; legend on; }\n  PovVisType { id 6; texture pigment{ rgbt 1 }; }"));
  EXPECT_EQ(at(none), "2:45");
  EXPECT_EQ(none.message(),
            "in 'legend': DensField 0 has no colour map to show: its PovVisType 6 has no macro (a legend "
            "applies the look's macro to a ramp over 'range')");
  EXPECT_EQ(load_error(pov("DensField { field F; label \"" + std::string(41, 'a') + "\"; }"))
                .message()
                .rfind("in 'label': expected at most 40 characters of text, found '", 0),
            0u);
  EXPECT_THROW(load(pov("DensField { field F; unit \"a\tb\"; }")), ConfigError);
}

TEST(PovrayConfig, StampAndDt) {
  const auto c = load(pov("stamp off;\n  dt 1e-4;"));
  EXPECT_FALSE(c.stamp);
  ASSERT_TRUE(c.dt);
  EXPECT_DOUBLE_EQ(*c.dt, 1e-4);
  EXPECT_EQ(load_error(pov("stamp no;")).message(), "in 'stamp': expected on or off, found 'no'");
  const auto e = load_error(pov("dt 0;"));
  EXPECT_EQ(at(e), "2:6");
  EXPECT_EQ(e.message(), "in 'dt': expected the solver's time step in seconds, above 0, found '0'");
  EXPECT_THROW(load(pov("dt -1;")), ConfigError);
}

TEST(PovrayError, DensFieldExpressionErrorsKeepTheirPlace) {
  const auto e = load_error(pov("DensField { field F; x L 0..'domainW'; }"));
  EXPECT_EQ(at(e), "2:31");
  EXPECT_EQ(e.message(), "in 'x': unknown variable 'domainW' (known: 'domainX', 'domainY', 'domainZ')");
  EXPECT_EQ(load_error(pov("DensField { field F; x L 1..; }")).message(),
            "in 'x': malformed range: expected a value after '..'");
  EXPECT_EQ(load_error(pov("DensField { field F; x L 1..2..3; }")).message(),
            "in 'x': malformed range: more than one '..' (expected a..b)");
  EXPECT_EQ(load_error(pov("DensField { field two words; }")).message(),
            "in 'field': expected a field identifier such as FIELD_VELOCITY, found 'two words'");
}

TEST(PovrayError, DensFieldNeedsTheDomain) {
  const auto e = load_error(pov("DensField { field F; x L 1..2; }"), Domain{});
  EXPECT_EQ(at(e), "2:3");
  EXPECT_EQ(e.message(), "DensField needs the domain size to resolve its cells");
}

TEST(PovrayError, UndefinedVisTypeReference) {
  const auto e =
      load_error(pov("PovVisType { id 5; }  PovVisType { id 2; }\n  DensField { field F; povvistype 7; }"));
  EXPECT_EQ(at(e), "3:35");
  EXPECT_EQ(e.message(), "povvistype 7 is not defined by any PovVisType block (defined ids: 2, 5)");
  EXPECT_EQ(load_error(pov("DensField { field F; povvistype 1; }")).message(),
            "povvistype 1 is not defined by any PovVisType block (none defined)");
  // Defined after its use is fine (listing 4 does that).
  EXPECT_EQ(*load(pov("DensField { field F; povvistype 1; }  PovVisType { id 1; }")).densfields[0].povvistype,
            1);
}

}  // namespace
}  // namespace povstream::config::test
