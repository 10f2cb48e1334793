// The Objects stage: records keyed by id across ranks (lowest rank wins, counted), history in frame order
// whichever writer wrote which frame, objects that vanish and return, records no adaptor would send. The
// real pipeline and the real server (raw DEALER ranks), the real POV-Ray parsing the frames.
#include "povstream/server/stages/objects_stage.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <regex>
#include <thread>

#include "ingest.hpp"
#include "povstream/adaptor.hpp"
#include "povstream/scene/atomic_file.hpp"
#include "povstream/scene/scene_writer.hpp"
#include "povstream/server/frame_pipeline.hpp"
#include "povstream/server/server.hpp"
#include "povstream/test/temp_dir.hpp"
#include "povstream/wire/object_record.hpp"
#include "wire_client.hpp"

namespace fs = std::filesystem;
using namespace std::chrono;
using namespace povstream::server;
using povstream::server::test::WireClient;
namespace rec = povstream::wire::object_record;

using povstream::test::TempDir;

namespace {

using Record = std::array<double, rec::kDoubles>;

Record sphere(std::uint64_t id, double x, double y, double z, double fy = 0, int vis = 1) {
  Record r{};
  rec::put_id(r.data(), id);
  r[rec::kShape] = rec::kShapeSphere;
  r[rec::kVisType] = vis;
  r[rec::kSize] = 2;
  r[rec::kPosition] = x, r[rec::kPosition + 1] = y, r[rec::kPosition + 2] = z;
  r[rec::kRotation] = 1;
  r[rec::kForce + 1] = fy;
  return r;
}

std::string read(const fs::path& p) {
  return povstream::scene::read_file(p.string());
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

const char* kPrm = R"(
povray {
  PovVisType { id 1; texture pigment{ rgb <0.1,0.2,1> }; track; force; }
  PovVisType { id 2; texture pigment{ rgb <1,0.2,0.1> }; }
  camera { position L <32,16,48>; lookAt L <32,16,8>; sky <0,1,0>; pointlight { position L <32,16,48>; } }
}
)";

std::shared_ptr<const RunConfig> run_config(std::uint64_t run_id = 1) {
  return make_run_config(run_id, 7, "objects.prm", kPrm, {64, 32, 16}, 1.0, {});
}

Payload objects_payload(int rank, int patch, const std::vector<Record>& records) {
  Payload p;
  p.rank = rank;
  p.kind = PayloadKind::Objects;
  p.patch = patch;
  p.type = ValueType::Float64;
  p.components = int(rec::kDoubles);
  p.gridded = false;
  p.records = records.size();
  p.bulk = std::make_shared<zmq::message_t>(records.data(), records.size() * sizeof(Record));
  return p;
}

// A stage (of another kind) whose frame 0 is written only after frame 1 was: frames reach the Objects
// stage's write out of order, on different writer threads.
class FrameOneFirst : public Stage {
 public:
  PayloadKind kind() const override { return PayloadKind::DensField; }
  std::string globals_section(const RunConfig&) const override { return ""; }
  std::vector<SceneFile> static_files(const RunConfig&) const override { return {}; }
  void write(const RunConfig&, const CompleteFrame& f, const std::string&, WrittenFrame&) const override {
    std::unique_lock<std::mutex> lock(mutex_);
    if (f.frame == 1) {
      done1_ = true;
      cv_.notify_all();
    } else if (f.frame == 0) {
      overlapped_ = cv_.wait_for(lock, seconds(30), [&] { return done1_; });
    }
  }
  mutable std::mutex mutex_;
  mutable std::condition_variable cv_;
  mutable bool done1_ = false, overlapped_ = false;
};

// The positions a track passes through, in order ("cylinder { <a>, <b>, r }" chain, POV-Ray <x,z,y>).
std::vector<std::string> track_points(const std::string& inc, std::uint64_t id) {
  const std::string head = "// track of object " + std::to_string(id) + ":";
  const auto at = inc.find(head);
  if (at == std::string::npos) return {};
  const auto end = inc.find("no_shadow", at);
  const std::string t = inc.substr(at, end - at);
  std::vector<std::string> pts;
  const std::regex sphere(R"(sphere \{ (<[^>]*>))");
  for (auto it = std::sregex_iterator(t.begin(), t.end(), sphere); it != std::sregex_iterator(); ++it)
    pts.push_back((*it)[1]);
  return pts;
}

}  // namespace

TEST(ObjectsStage, TracksAndTheLargestForceFollowFrameOrderWhicheverWriterWritesAFrame) {
  TempDir dir;
  PipelineOptions o;
  o.out = dir.path().string();
  o.writers = 3;
  std::vector<std::unique_ptr<Stage>> stages;
  auto* gate = new FrameOneFirst;
  stages.emplace_back(gate);
  stages.push_back(std::make_unique<stages::ObjectsStage>());
  const auto run = run_config();
  const int frames = 8;
  // Object 1 moves along x; its force peaks (8) at frame 3, then falls.
  const auto force = [](int f) { return f <= 3 ? 2.0 * (f + 1) : 8.0 - f; };
  {
    FramePipeline pipeline(o, nullptr, std::move(stages));
    for (int f = 0; f < frames; ++f) {
      CompleteFrame cf;
      cf.frame = f;
      cf.step = 10 * f;
      cf.payloads[PayloadKind::Objects].push_back(objects_payload(0, 0, {sphere(1, 4 + f, 16, 8, force(f))}));
      pipeline.enqueue(run, std::move(cf));
    }
    pipeline.close();
    EXPECT_EQ(pipeline.written(), std::uint64_t(frames));
  }
  EXPECT_TRUE(gate->overlapped_) << "frame 1 was not written before frame 0: the test proves nothing";
  double max_so_far = 0;
  for (int f = 0; f < frames; ++f) {
    const std::string inc = read(dir.path() / ("dat/Objects_" + std::to_string(f) + ".inc"));
    max_so_far = std::max(max_so_far, force(f));
    const auto pts = track_points(inc, 1);
    ASSERT_EQ(pts.size(), std::size_t(f + 1)) << "frame " << f << "\n" << inc;
    for (int g = 0; g <= f; ++g)
      EXPECT_EQ(pts[std::size_t(g)], "<" + std::to_string(4 + g) + ", 8, 16>") << "frame " << f;
    const std::string want = "of the run's largest " + povstream::scene::pov_number(max_so_far) + "\n";
    EXPECT_NE(inc.find(want), std::string::npos) << "frame " << f << " wants " << want << inc;
    EXPECT_NE(inc.find("(step " + std::to_string(10 * f) + ")"), std::string::npos);
  }
}

TEST(ObjectsStage, ARunWithoutObjectsWritesNoInclude) {
  TempDir dir;
  PipelineOptions o;
  o.out = dir.path().string();
  {
    FramePipeline pipeline(o, nullptr);
    CompleteFrame cf;
    pipeline.enqueue(run_config(), std::move(cf));
    pipeline.close();
    EXPECT_EQ(pipeline.written(), 1u);
  }
  EXPECT_FALSE(fs::exists(dir.path() / "dat/Objects_0.inc"));
  const std::string g = read(dir.path() / "Globals.inc");
  EXPECT_NE(g.find("#if (file_exists(concat(\"dat/Objects_\""), std::string::npos) << g;
}

// A server that received its first frame late (frame 5): the tracks start there, and the include says so.
TEST(ObjectsStage, AServerAttachedDuringTheRunSaysWhereItsTracksStart) {
  TempDir dir;
  FrameWriter writer(dir.path().string());
  const auto run = run_config();
  for (std::uint64_t f = 5; f < 7; ++f) {
    CompleteFrame cf;
    cf.frame = f;
    cf.payloads[PayloadKind::Objects].push_back(objects_payload(0, 0, {sphere(3, double(f), 2, 3)}));
    WrittenFrame w = writer.write(*run, cf);
    writer.commit(*run, w);
  }
  const std::string inc = read(dir.path() / "dat/Objects_6.inc");
  EXPECT_NE(inc.find("// Tracks start at frame 5, the first frame this server received (it attached during "
                     "the run)"),
            std::string::npos)
      << inc;
  EXPECT_EQ(track_points(inc, 3).size(), 2u);
  EXPECT_NE(inc.find("// track of object 3: 2 positions from frame 5"), std::string::npos) << inc;
}

// --- the real server, fed by raw DEALER ranks ------------------------------------------------------------

namespace {

constexpr std::uint64_t kRun = 0x0b1ec7, kDigest = 0xfeed;

// A real server on a free local port, writing to `out`, running on its own thread until its run ends.
struct RunningServer {
  static ServeOptions options(const fs::path& out, int writers) {
    ServeOptions o;
    o.listen = "tcp://127.0.0.1:*";
    o.out = out.string();
    o.exit_after_run = true;
    o.writers = writers;
    return o;
  }
  RunningServer(const fs::path& out, int writers) : server(options(out, writers)) {
    thread = std::thread([this] { rc = server.run(stop); });
  }
  ~RunningServer() {
    if (thread.joinable()) {
      stop = true;
      thread.join();
    }
  }
  int join() {
    thread.join();
    return rc;
  }
  Server server;
  std::atomic<bool> stop{false};
  std::atomic<int> rc{-2};
  std::thread thread;
};

void send_objects(WireClient& c, std::uint64_t frame, std::uint32_t patch, const std::vector<Record>& records,
                  std::uint32_t components = rec::kDoubles) {
  auto h = c.header();
  auto* p = h.mutable_payload();
  p->set_frame(frame);
  p->set_kind(povstream::wire::PAYLOAD_KIND_OBJECTS);
  p->set_patch(patch);
  p->set_encoding(povstream::wire::ENCODING_RAW);
  p->set_type(povstream::wire::VALUE_TYPE_FLOAT64);
  p->set_components(components);
  const std::size_t values = records.size() * rec::kDoubles;
  p->set_records(values / components);
  c.send(h, records.data(), values * sizeof(double));
}

void wait_bye(WireClient& c) {
  for (auto end = steady_clock::now() + seconds(60); steady_clock::now() < end;) {
    const auto h = c.receive(milliseconds(100));
    if (h && h->has_ack() && h->ack().bye()) return;
  }
}

int povray_parse(const fs::path& out, int timestep, std::string* log) {
  std::ofstream(out / "parse.pov") << "#include \"Globals.inc\"\n"
                                      "camera { location <32, 60, 16> look_at <32, 0, 16> }\n";
  const std::string cmd =
      "cd '" + out.string() +
      "' && '" POVRAY_EXECUTABLE "' -D +W16 +H8 Declare=timestep=" + std::to_string(timestep) +
      " +Iparse.pov +Oparse.png > parse.log 2>&1 < /dev/null";
  const int status = std::system(cmd.c_str());
  *log = read(out / "parse.log");
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

// Object 1 moves along x across the border of rank 0's and rank 1's blocks (x = 32): rank 0 reports it,
// then rank 1; in frame 3 both do (a shadow copy at another y: rank 0's is kept). Object 2 vanishes in
// frames 3 and 4 and returns. Frame 1 has records no adaptor sends (NaN, unknown shape) and a payload of
// the wrong layout: they are refused and the frame is still written and parses.
TEST(ObjectsServer, AnObjectAcrossARankBorderIsOneObjectWithOneUnbrokenTrack) {
  TempDir dir;
  const fs::path out = dir.path() / "out";
  RunningServer running(out, 3);
  Server& server = running.server;
  const int frames = 8;
  const auto x_of = [](int f) { return 12.0 + 6 * f; };
  {
    WireClient r0(server.bound_endpoint(), 0, kRun), r1(server.bound_endpoint(), 1, kRun);
    r0.hello(2, kDigest);
    r1.hello(2, kDigest);
    r0.config(kPrm, {64, 32, 16}, kDigest);
    for (int f = 0; f < frames; ++f) {
      const double x = x_of(f);
      std::uint32_t m0 = 0, m1 = 0;
      std::vector<Record> on0, on1;
      (x < 32 ? on0 : on1).push_back(sphere(1, x, 16, 8, f == 2 ? 0 : 1 + f % 3));
      if (f == 3) on1.push_back(sphere(1, x, 26, 8, 1));  // the shadow copy on rank 1
      if (f < 3 || f > 4) on0.push_back(sphere(2, 20, 8, 8, 0, 2));
      if (f == 1) {
        Record bad = sphere(9, std::nan(""), 1, 1);
        on0.push_back(bad);
        bad = sphere(10, 1, 1, 1);
        bad[rec::kShape] = 7;
        on0.push_back(bad);
        send_objects(r1, f, 1, {sphere(11, 1, 1, 1)}, 11);  // 2 records of 11 values: not objects
        ++m1;
      }
      // Rank 1 sends its records first: arrival order must not matter.
      if (!on1.empty()) send_objects(r1, f, 0, on1), ++m1;
      if (!on0.empty()) send_objects(r0, f, 0, on0), ++m0;
      r0.end_of_frame(f, 10 * f, m0, kDigest);
      r1.end_of_frame(f, 10 * f, m1, kDigest);
    }
    r0.bye(frames, frames, 0);
    r1.bye(frames, frames, 0);
    wait_bye(r0);
    wait_bye(r1);
  }
  ASSERT_EQ(running.join(), 0);
  ASSERT_EQ(server.counters().frames_written, std::uint64_t(frames));

  // One object 1 in every frame, drawn once, and one track through every position it had, in order.
  for (int f = 0; f < frames; ++f) {
    const std::string inc = read(out / ("dat/Objects_" + std::to_string(f) + ".inc"));
    EXPECT_EQ(count(inc, "// object 1: sphere"), 1u) << inc;
    EXPECT_NE(inc.find("#declare object1_position = <" + povstream::scene::pov_number(x_of(f)) + ", 8, 16>;"),
              std::string::npos)
        << "frame " << f << ": rank 0's record of frame 3 kept\n"
        << inc;
    const auto pts = track_points(inc, 1);
    ASSERT_EQ(pts.size(), std::size_t(f + 1)) << inc;
    for (int g = 0; g <= f; ++g)
      EXPECT_EQ(pts[std::size_t(g)], "<" + povstream::scene::pov_number(x_of(g)) + ", 8, 16>");
  }
  const std::string f3 = read(out / "dat/Objects_3.inc");
  EXPECT_NE(
      f3.find("// 1 duplicate record(s) of 1 id(s) in this frame, the lowest rank's kept: 1 (ranks 0 1)"),
      std::string::npos)
      << f3;
  // Frame 1: the bad records are not there, the good ones are.
  const std::string f1 = read(out / "dat/Objects_1.inc");
  EXPECT_EQ(f1.find("object9_"), std::string::npos);
  EXPECT_EQ(f1.find("object10_"), std::string::npos);
  EXPECT_EQ(f1.find("object11_"), std::string::npos);
  EXPECT_EQ(f1.find("nan"), std::string::npos);
  EXPECT_NE(f1.find("// object 2: sphere"), std::string::npos);
  // Zero force (frame 2): no cone.
  const std::string f2 = read(out / "dat/Objects_2.inc");
  EXPECT_NE(f2.find("// force of object 1: 0, not drawn"), std::string::npos) << f2;
  EXPECT_EQ(f2.find("cone {"), std::string::npos);
  // Object 2 absent in frames 3 and 4: declared with its last state, not drawn; back in frame 5.
  for (int f : {3, 4}) {
    const std::string inc = read(out / ("dat/Objects_" + std::to_string(f) + ".inc"));
    EXPECT_NE(inc.find("#declare object2_position = <20, 8, 8>;\n#declare object2_rotation = <0, 0, 0>;\n"
                       "#declare object2_present = false;"),
              std::string::npos)
        << inc;
    EXPECT_EQ(inc.find("// object 2:"), std::string::npos) << inc;
  }
  EXPECT_NE(read(out / "dat/Objects_5.inc").find("#declare object2_present = true;"), std::string::npos);
  // Every frame parses in POV-Ray, the early ones after the later ones were written.
  for (int f : {7, 1, 3, 0}) {
    std::string log;
    EXPECT_EQ(povray_parse(out, f, &log), 0) << "frame " << f << "\n" << log;
  }
}

// --- ingest: Objects payloads are records ------------------------------------------------------------------

TEST(ObjectsIngest, RecordPayloadsAreCheckedAgainstTheirCountAndABoxIsRefused) {
  zmq::context_t ctx(1);
  zmq::socket_t router(ctx, zmq::socket_type::router);
  router.bind("inproc://objects-ingest");
  std::vector<std::string> rejected;
  std::vector<CompleteFrame> delivered;
  Ingest ingest(
      router, 16, [&](const std::string& why) { rejected.push_back(why); },
      [&](std::shared_ptr<const RunConfig>, CompleteFrame f) { delivered.push_back(std::move(f)); });
  const auto header = [] {
    povstream::wire::Header h;
    h.set_version(povstream::wire::VERSION_CURRENT);
    h.set_run_id(kRun);
    h.set_rank(0);
    return h;
  };
  const auto handle = [&](const povstream::wire::Header& h, const std::string* bulk = nullptr) {
    std::vector<zmq::message_t> parts;
    parts.emplace_back(std::string("id"));
    parts.emplace_back(h.SerializeAsString());
    if (bulk) parts.emplace_back(bulk->data(), bulk->size());
    ingest.handle(parts);
  };
  auto h = header();
  h.mutable_hello()->set_size(1);
  h.mutable_hello()->set_config_digest(kDigest);
  handle(h);
  h = header();
  auto* c = h.mutable_config();
  c->set_parameter_text(kPrm);
  for (int n : {64, 32, 16}) c->add_domain(n);
  c->set_dx(1);
  c->set_config_digest(kDigest);
  handle(h);
  const std::vector<Record> two{sphere(1, 1, 2, 3), sphere(2, 4, 5, 6)};
  const std::string bulk(reinterpret_cast<const char*>(two.data()), two.size() * sizeof(Record));
  auto payload = [&](std::uint64_t records) {
    auto p = header();
    auto* w = p.mutable_payload();
    w->set_frame(0);
    w->set_kind(povstream::wire::PAYLOAD_KIND_OBJECTS);
    w->set_encoding(povstream::wire::ENCODING_RAW);
    w->set_type(povstream::wire::VALUE_TYPE_FLOAT64);
    w->set_components(rec::kDoubles);
    w->set_records(records);
    return p;
  };
  auto boxed = payload(2);
  auto* b = boxed.mutable_payload()->mutable_box();
  b->set_xlo(1), b->set_ylo(1), b->set_zlo(1), b->set_xhi(2), b->set_yhi(1), b->set_zhi(1);
  handle(boxed, &bulk);
  handle(payload(3), &bulk);
  ASSERT_EQ(rejected.size(), 2u);
  EXPECT_NE(rejected[0].find("an Objects payload without a record count"), std::string::npos) << rejected[0];
  EXPECT_NE(rejected[1].find("an Objects payload (3 records, 22 x float64) has 352 bytes, it needs 528"),
            std::string::npos)
      << rejected[1];
  handle(payload(2), &bulk);
  h = header();
  auto* e = h.mutable_end_of_frame();
  e->set_frame(0);
  e->set_messages(1);
  e->set_config_digest(kDigest);
  handle(h);
  ASSERT_EQ(delivered.size(), 1u);
  const auto& got = delivered[0].of(PayloadKind::Objects);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_FALSE(got[0].gridded);
  EXPECT_EQ(got[0].records, 2u);
  EXPECT_EQ(got[0].bytes(), bulk.size());
}

// --- ids over the whole uint64 range, through the real adaptor and the real server ---------------------

namespace {

povstream_object ball(std::uint64_t id, double x, double y, double z) {
  povstream_object o{};
  o.id = id;
  o.shape = POVSTREAM_SPHERE;
  o.vis_type = 1;
  o.size[0] = 2;
  o.position[0] = x, o.position[1] = y, o.position[2] = z;
  o.rotation[0] = 1;
  o.force[1] = 1;
  return o;
}

}  // namespace

// mesa_pd's UIDs carry the owning rank in their top bits: every id a rank > 0 makes is 2^53 or more. The
// ids 2^53 and 2^53 + 1 (the same double) are two objects; (1 << 63) | 5 and 2^64 - 1 keep their digits; a
// camera follows object 2^64 - 1; POV-Ray parses every frame through that camera.
TEST(ObjectsServer, IdsOverTheWholeUint64RangeKeepTheirDigitsFromAdaptorToPovRay) {
  TempDir dir;
  const fs::path out = dir.path() / "out";
  RunningServer running(out, 2);
  Server& server = running.server;

  const std::uint64_t a = 1ull << 53, b = a + 1, c = (1ull << 63) | 5, last = ~0ull;
  const std::string prm = (dir.path() / "ids.prm").string();
  std::ofstream(prm) << R"(
povray {
  PovVisType { id 1; texture pigment{ rgb <0.1,0.2,1> }; track; force; }
  camera { position L <32,16,48>; lookAt object18446744073709551615_position; sky <0,1,0>;
           pointlight { position L <32,16,48>; } }
}
)";
  const int frames = 3;
  {
    povstream::AdaptorOptions ao;
    ao.parameter_file = prm;
    ao.domain = {64, 32, 16};
    ao.endpoint = server.bound_endpoint();
    auto ad = povstream::Adaptor::open(ao, std::make_unique<povstream::adaptor::SerialComm>());
    for (int f = 0; f < frames; ++f) {
      std::vector<povstream_object> objs{ball(a, 10, 8, 8), ball(c, 30, 8, 8), ball(last, 40 + f, 20, 8)};
      if (f != 1) objs.push_back(ball(b, 20, 8, 8));  // absent in frame 1: its own object, not a's
      ASSERT_TRUE(ad->begin_frame(f));
      EXPECT_EQ(ad->put_objects(objs.data(), objs.size()), 0u) << ad->last_objects_error();
      EXPECT_EQ(ad->end_frame(), povstream::FrameStatus::Ok);
    }
    ad->close();
    EXPECT_EQ(ad->stats().objects_rejected, 0u);
    EXPECT_EQ(ad->stats().frames_delivered, std::uint64_t(frames));
  }
  ASSERT_EQ(running.join(), 0);
  ASSERT_EQ(server.counters().frames_written, std::uint64_t(frames));

  for (int f = 0; f < frames; ++f) {
    const std::string inc = read(out / ("dat/Objects_" + std::to_string(f) + ".inc"));
    EXPECT_NE(inc.find("#declare object9007199254740992_position = <10, 8, 8>;\n"
                       "#declare object9007199254740992_rotation = <0, 0, 0>;\n"
                       "#declare object9007199254740992_present = true;"),
              std::string::npos)
        << inc;
    EXPECT_NE(inc.find("#declare object9007199254740993_position = <20, 8, 8>;\n"
                       "#declare object9007199254740993_rotation = <0, 0, 0>;\n"
                       "#declare object9007199254740993_present = " +
                       std::string(f == 1 ? "false" : "true") + ";"),
              std::string::npos)
        << inc;
    EXPECT_NE(inc.find("#declare object9223372036854775813_position = <30, 8, 8>;"), std::string::npos)
        << inc;
    EXPECT_NE(
        inc.find("#declare object18446744073709551615_position = <" + std::to_string(40 + f) + ", 8, 20>;"),
        std::string::npos)
        << inc;
    EXPECT_EQ(count(inc, "// object 9007199254740992: sphere"), 1u) << inc;
    EXPECT_EQ(count(inc, "// object 9007199254740993: sphere"), f == 1 ? 0u : 1u) << inc;
    EXPECT_EQ(count(inc, "// object 9223372036854775813: sphere"), 1u) << inc;
    EXPECT_EQ(count(inc, "// object 18446744073709551615: sphere"), 1u) << inc;
    EXPECT_EQ(count(inc, "_present = "), 4u) << "four objects, none merged\n" << inc;
    EXPECT_EQ(inc.find("duplicate"), std::string::npos) << inc;
    const auto pts = track_points(inc, last);
    ASSERT_EQ(pts.size(), std::size_t(f + 1)) << inc;
    for (int g = 0; g <= f; ++g) EXPECT_EQ(pts[std::size_t(g)], "<" + std::to_string(40 + g) + ", 8, 20>");
    EXPECT_NE(inc.find("// force of object 18446744073709551615:"), std::string::npos) << inc;
  }
  const std::string cam = read(out / "Cam0.pov");
  EXPECT_NE(cam.find("povstream_camera_look_at = object18446744073709551615_position;"), std::string::npos) << cam;
  // POV-Ray parses the identifiers (35 characters at most) and the camera following the last one.
  for (int f : {2, 0, 1}) {
    const std::string cmd = "cd '" + out.string() +
                            "' && '" POVRAY_EXECUTABLE "' -D +W16 +H8 Declare=timestep=" + std::to_string(f) +
                            " +ICam0.pov +Oids.png > ids.log 2>&1 < /dev/null";
    const int status = std::system(cmd.c_str());
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "frame " << f << "\n"
                                                               << read(out / "ids.log");
  }
}
