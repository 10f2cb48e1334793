// Hostile and broken input (docs/RELIABILITY.md): every check of decode.hpp refuses what it must with a
// reason, the caps hold (ranks, masks, pending bytes), and frames full of NaN, infinities and absurd
// objects are written, counted and parsed by the real POV-Ray.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "decode.hpp"
#include "ingest.hpp"
#include "povstream.pb.h"
#include "povstream/config/parameter_file.hpp"
#include "povstream/scene/atomic_file.hpp"
#include "povstream/scene/scene_writer.hpp"
#include "povstream/server/frame_assembler.hpp"
#include "povstream/server/frame_writer.hpp"
#include "povstream/test/temp_dir.hpp"
#include "povstream/test/wire_messages.hpp"
#include "povstream/wire/cell_mask.hpp"
#include "povstream/wire/object_record.hpp"

namespace fs = std::filesystem;
namespace wire = povstream::wire;
namespace rec = povstream::wire::object_record;
namespace config = povstream::config;
using namespace povstream::server;

using povstream::test::TempDir;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

const char* kPrm = R"(
povray {
  PovVisType { id 1; texture pigment{ rgb <0.1,0.2,1> }; track; force; }
  DensField { x L 1..8; y L 1..6; z L 1..4; field FIELD_DENS; range 0..1; }
  CellField { flag { value 256; } }
  camera { position L <4,20,2>; lookAt L <4,3,2>; pointlight { position L <4,20,2>; } }
  resource { file "colors.inc"; }
}
freesurface { smoothsurface 0.5; }
)";

std::shared_ptr<const RunConfig> run_config(const std::string& text = kPrm,
                                            std::map<int, std::string> resources = {}) {
  return make_run_config(1, 7, "hostile.prm", text, {8, 6, 4}, 1.0, std::move(resources));
}

// What check_* said about an input: "" (accepted) or its reason.
struct Case {
  std::string what;      // the malformed input, for the failure message
  std::string reason;    // what the check returned
  std::string expected;  // a part of the reason
};

void expect_refused(const std::vector<Case>& cases) {
  for (const Case& c : cases)
    EXPECT_NE(c.reason.find(c.expected), std::string::npos)
        << c.what << ": expected a reason with '" << c.expected << "', got '" << c.reason << "'";
}

wire::Header hello(std::uint32_t rank, std::uint32_t size, const std::string& host = "node1") {
  wire::Header h = povstream::test::header_of_run(5, rank);
  h.mutable_hello()->set_size(size);
  h.mutable_hello()->set_host(host);
  return h;
}

wire::Config wire_config(std::array<long long, 3> domain = {8, 6, 4}, double dx = 1) {
  wire::Config c;
  c.set_parameter_text(kPrm);
  c.set_parameter_path("hostile.prm");
  for (long long n : domain) c.add_domain(static_cast<std::int32_t>(n));
  c.set_dx(dx);
  return c;
}

Payload gridded(PayloadKind kind, int item, int sub, std::array<int, 3> lo, std::array<int, 3> hi) {
  Payload p;
  p.kind = kind;
  p.item = item;
  p.sub = sub;
  p.gridded = true;
  p.box.lo = lo;
  p.box.hi = hi;
  return p;
}

Payload records(PayloadKind kind, std::uint64_t n) {
  Payload p;
  p.kind = kind;
  p.gridded = false;
  p.records = n;
  return p;
}

}  // namespace

// --- decode.hpp: pure checks -------------------------------------------------------------------------------

TEST(Hostile, HellosOfAbsurdRunsAndHostileHostNamesAreRefused) {
  EXPECT_EQ(check_hello(hello(0, 2)), "");
  EXPECT_EQ(check_hello(hello(3, kMaxRanks)), "");
  expect_refused({
      {"size 0", check_hello(hello(0, 0)), "hello from rank 0 of 0"},
      {"rank beyond size", check_hello(hello(2, 2)), "hello from rank 2 of 2"},
      {"2^31 ranks", check_hello(hello(0, 1u << 31)), "more than MPI can have"},
      {"2^31-1 ranks", check_hello(hello(0, (1u << 31) - 1)), "more than this server serves (1048576)"},
      {"kMaxRanks+1", check_hello(hello(0, kMaxRanks + 1)), "more than this server serves"},
      {"long host", check_hello(hello(0, 1, std::string(300, 'h'))),
       "a host name of 300 bytes (at most 255)"},
      {"newline in host", check_hello(hello(0, 1, "node\n[error] forged")), "control characters"},
      {"escape in host", check_hello(hello(0, 1, "node\x1b[2J")), "control characters in its host name"},
  });
}

TEST(Hostile, ConfigsWithAbsurdDomainsSizesAndResourcesAreRefused) {
  EXPECT_EQ(check_config(wire_config()), "");
  wire::Config two = wire_config();
  two.mutable_domain()->RemoveLast();
  wire::Config text = wire_config();
  text.set_parameter_text(std::string(kMaxParameterTextBytes + 1, ' '));
  wire::Config path = wire_config();
  path.set_parameter_path("a\nb");
  wire::Config many = wire_config();
  for (std::size_t i = 0; i <= kMaxResources; ++i) many.add_resources()->set_index(std::uint32_t(i));
  wire::Config twice = wire_config();
  twice.add_resources()->set_index(0);
  twice.add_resources()->set_index(0);
  wire::Config index = wire_config();
  index.add_resources()->set_index(4000000000u);
  wire::Config name = wire_config();
  auto* r = name.add_resources();
  r->set_index(0);
  r->set_file("x.inc\n#declare");
  wire::Config big = wire_config();
  for (int i = 0; i < 3; ++i) {
    auto* b = big.add_resources();
    b->set_index(std::uint32_t(i));
    b->set_content(std::string(kMaxResourceBytes / 2, 'x'));
  }
  expect_refused({
      {"2-d domain", check_config(two), "a domain of 2 sizes"},
      {"zero cells", check_config(wire_config({0, 6, 4})), "the domain size 0 along x"},
      {"negative cells", check_config(wire_config({8, -6, 4})), "the domain size -6 along y"},
      {"2^30 along z", check_config(wire_config({8, 6, 1 << 30})), "the domain size 1073741824 along z"},
      {"2^48 cells", check_config(wire_config({1 << 16, 1 << 16, 1 << 16})), "more than 2147483648 cells"},
      {"dx NaN", check_config(wire_config({8, 6, 4}, kNaN)), "the cell size dx"},
      {"dx inf", check_config(wire_config({8, 6, 4}, kInf)), "the cell size dx"},
      {"dx negative", check_config(wire_config({8, 6, 4}, -1)), "the cell size dx"},
      {"dx 0", check_config(wire_config({8, 6, 4}, 0)), "the cell size dx"},
      {"17 MiB text", check_config(text), "a parameter text of 16777217 bytes"},
      {"newline in path", check_config(path), "the parameter path 'a?b'"},
      {"1025 resources", check_config(many), "1025 resources (at most 1024)"},
      {"index twice", check_config(twice), "resource 0 twice"},
      {"huge index", check_config(index), "resource index 4000000000"},
      {"newline in name", check_config(name), "named 'x.inc?#declare'"},
      {"768 MiB resources", check_config(big), "bytes of resources (at most 536870912)"},
  });
}

TEST(Hostile, StringsThatWouldBreakTheSceneAreRefused) {
  EXPECT_EQ(check_run(*run_config()), "");
  const auto with = [](const std::string& povray_body, const std::string& outside = "") {
    return "povray {\n" + povray_body + "\n}\n" + outside;
  };
  const auto run = [](const std::string& text) {
    try {
      // A user resource, if the text has one, arrived (as resource 0).
      return check_run(*run_config(text, text.find("file (") != std::string::npos
                                             ? std::map<int, std::string>{{0, "x"}}
                                             : std::map<int, std::string>{}));
    } catch (const std::exception& e) {
      return std::string("parse: ") + e.what();
    }
  };
  expect_refused({
      {"../ include", run(with("resource { file \"../../etc/passwd\"; }")), "path component '..'"},
      {"absolute include", run(with("resource { file \"/etc/passwd\"; }")), "is an absolute path"},
      {"quote in include", run(with(R"(resource { file "a\" #declare X=1; "; })")), "holds the character 92"},
      {"space in include", run(with("resource { file \"a b.inc\"; }")), "holds the character 32"},
      {"dot include", run(with("resource { file \"./x.inc\"; }")), "path component '.'"},
      {"newline in a user resource's name", run(with("resource { file (a\n#declare X = 1); }")),
       "control characters in its name"},
      {"directive in a texture",
       run(with("PovVisType { id 1; texture pigment { rgb 1 } #end #declare X=1; }")),
       "its texture holds a directive"},
      {"directive in an interior", run(with("PovVisType { id 1; interior I #fopen F \"x\" write; }")),
       "its interior holds a directive"},
      {"macro not an identifier", run(with("PovVisType { id 1; macro M() #declare; }")),
       "is not an identifier"},
      {"unquantizable range", run(with("DensField { field F; range -1e308..1e308; }")),
       "its range cannot be quantized"},
      {"infinite camera", run(with("camera { position L <1e308*10,1,1>; lookAt L <1,2,3>; }")),
       "number out of range"},
  });
  // A '#' in a string of inline text is no directive: accepted.
  EXPECT_EQ(run(with("PovVisType { id 1; texture pigment { image_map { png \"a#b.png\" } }; }")), "");
}

TEST(Hostile, PayloadsOutsideTheRunsBoxesAreRefusedForEveryKind) {
  const auto run = run_config();
  const RunConfig& r = *run;
  EXPECT_EQ(check_placement(r, gridded(PayloadKind::DensField, 0, 0, {1, 1, 1}, {8, 6, 4})), "");
  EXPECT_EQ(check_placement(r, gridded(PayloadKind::CellField, 0, 0, {1, 1, 1}, {8, 6, 4})), "");
  EXPECT_EQ(check_placement(r, gridded(PayloadKind::Surface, 0, 0, {1, 1, 1}, {8, 6, 4})), "");
  EXPECT_EQ(check_placement(r, records(PayloadKind::Surface, 192)), "");
  EXPECT_EQ(check_placement(r, records(PayloadKind::Objects, 3)), "");
  expect_refused({
      {"DensField beyond x", check_placement(r, gridded(PayloadKind::DensField, 0, 0, {1, 1, 1}, {9, 6, 4})),
       "is not inside the cells the DensField ships"},
      {"DensField 3", check_placement(r, gridded(PayloadKind::DensField, 3, 0, {1, 1, 1}, {1, 1, 1})),
       "a payload for DensField 3, the configuration has 1"},
      {"DensField as records", check_placement(r, records(PayloadKind::DensField, 4)), "is not inside"},
      {"CellField below 1", check_placement(r, gridded(PayloadKind::CellField, 0, 0, {0, 1, 1}, {2, 2, 2})),
       "is not inside the CellField's"},
      {"CellField flag 1", check_placement(r, gridded(PayloadKind::CellField, 0, 1, {1, 1, 1}, {2, 2, 2})),
       "flag 1 of CellField 0, which has 1"},
      {"Surface mask beyond z", check_placement(r, gridded(PayloadKind::Surface, 0, 0, {1, 1, 1}, {8, 6, 5})),
       "is not inside the domain"},
      {"Surface values beyond the domain", check_placement(r, records(PayloadKind::Surface, 193)),
       "more than the domain's 192 cells"},
      {"Objects over a box", check_placement(r, gridded(PayloadKind::Objects, 0, 0, {1, 1, 1}, {1, 1, 1})),
       "objects are records"},
      {"2^21 objects", check_placement(r, records(PayloadKind::Objects, kMaxObjectRecords + 1)),
       "records (at most 1048576)"},
  });
}

TEST(Hostile, PayloadHeadersWithAbsurdBoxesCountsAndEnumsAreRefused) {
  const auto check = [](const std::function<void(wire::Payload&)>& edit, std::size_t bytes = 8) {
    wire::Payload w;
    w.set_kind(wire::PAYLOAD_KIND_DENSFIELD);
    w.set_encoding(wire::ENCODING_RAW);
    w.set_type(wire::VALUE_TYPE_FLOAT64);
    w.set_components(1);
    auto* b = w.mutable_box();
    b->set_xlo(1), b->set_ylo(1), b->set_zlo(1), b->set_xhi(1), b->set_yhi(1), b->set_zhi(1);
    edit(w);
    zmq::message_t bulk(bytes);
    Payload p;
    return check_payload(w, bulk, &p);
  };
  EXPECT_EQ(check([](wire::Payload&) {}), "");
  expect_refused({
      {"kind 0", check([](wire::Payload& w) { w.set_kind(wire::PAYLOAD_KIND_UNSPECIFIED); }),
       "without a kind"},
      {"kind 99", check([](wire::Payload& w) { w.set_kind(static_cast<wire::PayloadKind>(99)); }),
       "unknown kind 99"},
      {"type 42", check([](wire::Payload& w) { w.set_type(static_cast<wire::ValueType>(42)); }),
       "unknown value type 42"},
      {"encoding 7", check([](wire::Payload& w) { w.set_encoding(static_cast<wire::Encoding>(7)); }),
       "encoding 7"},
      {"0 components", check([](wire::Payload& w) { w.set_components(0); }), "0 components"},
      {"2^31 components", check([](wire::Payload& w) { w.set_components(1u << 31); }),
       "components per value"},
      {"item 2^30", check([](wire::Payload& w) { w.set_item(1u << 30); }), "for item 1073741824"},
      {"patch 2^30", check([](wire::Payload& w) { w.set_patch(1u << 30); }), "patch number 1073741824"},
      {"full int box", check([](wire::Payload& w) {
         w.mutable_box()->set_xlo(std::numeric_limits<int>::min());
         w.mutable_box()->set_xhi(std::numeric_limits<int>::max());
       }),
       "more than 16777216 cells along an axis"},
      {"huge declared size", check([](wire::Payload& w) {
         w.mutable_box()->set_xhi(1 << 20), w.mutable_box()->set_yhi(1 << 20),
             w.mutable_box()->set_zhi(1 << 20);
       }),
       "has 8 bytes, it needs 9223372036854775808"},
      {"more than 2^64 bytes", check([](wire::Payload& w) {
         w.set_components(1u << 10);
         w.mutable_box()->set_xhi(1 << 24), w.mutable_box()->set_yhi(1 << 24),
             w.mutable_box()->set_zhi(1 << 24);
       }),
       "it needs more than 2^64"},
      {"reversed box", check([](wire::Payload& w) { w.mutable_box()->set_xlo(5); }), "empty box"},
      {"no extent", check([](wire::Payload& w) { w.clear_box(); }), "without a cell box"},
      {"short bulk", check([](wire::Payload&) {}, 7), "has 7 bytes, it needs 8"},
      {"Surface part 9", check([](wire::Payload& w) {
         w.set_kind(wire::PAYLOAD_KIND_SURFACE);
         w.set_sub(9);
       }),
       "unknown part 9"},
      {"2^40 records", check([](wire::Payload& w) {
         w.set_kind(wire::PAYLOAD_KIND_OBJECTS);
         w.set_records(std::uint64_t(1) << 40);
       }),
       "absurd: more than 2147483648"},
      {"CellField unchanged with bytes", check([](wire::Payload& w) {
         w.set_kind(wire::PAYLOAD_KIND_CELLFIELD);
         w.set_encoding(wire::ENCODING_BITMASK);
         w.set_type(wire::VALUE_TYPE_UINT8);
         w.set_unchanged(true);
       }),
       "an unchanged CellField payload with 8 bytes"},
  });
  // Headers that do not parse, or speak another version.
  std::vector<zmq::message_t> parts;
  parts.emplace_back(std::string("id"));
  parts.emplace_back(std::string("\xff\xff\xff\xff\x0f", 5));
  wire::Header h;
  EXPECT_EQ(decode_header(parts, &h), "header does not decode");
  wire::Header v1;
  v1.set_version(wire::VERSION_1);
  parts[1] = zmq::message_t(v1.SerializeAsString());
  EXPECT_NE(
      decode_header(parts, &h).find("protocol version 1, this server speaks 4 (an older povstream adaptor: "
                                    "rebuild the solver against this povstream"),
      std::string::npos)
      << decode_header(parts, &h);
  wire::Header v2;
  v2.set_version(wire::VERSION_2);  // an object's id as a float64: never misread
  parts[1] = zmq::message_t(v2.SerializeAsString());
  EXPECT_NE(decode_header(parts, &h).find("protocol version 2, this server speaks 4 (an older"),
            std::string::npos);
  wire::Header v3;
  v3.set_version(wire::VERSION_3);  // no Ack.redirect: its ranks would not follow a K-process job
  parts[1] = zmq::message_t(v3.SerializeAsString());
  EXPECT_NE(decode_header(parts, &h).find("protocol version 3, this server speaks 4 (an older"),
            std::string::npos);
  wire::Header v5;
  v5.set_version(static_cast<wire::Version>(5));
  parts[1] = zmq::message_t(v5.SerializeAsString());
  EXPECT_NE(decode_header(parts, &h).find("protocol version 5, this server speaks 4 (a newer"),
            std::string::npos);
  parts.resize(1);
  EXPECT_EQ(decode_header(parts, &h), "header does not decode");
}

// --- the caps, on the real assembler and ingest
// ----------------------------------------------------------------

TEST(Hostile, PendingBytesBeyondTheCapGiveTheOldestFramesUp) {
  FrameAssembler a(16, 1000);
  a.set_ranks(2);
  const auto payload = [](std::size_t bytes) {
    Payload p;
    p.rank = 0;
    p.bulk = std::make_shared<zmq::message_t>(bytes);
    return p;
  };
  a.add_payload(0, payload(400));
  a.add_payload(1, payload(400));
  EXPECT_EQ(a.pending_bytes(), 800u);
  a.add_payload(2, payload(400));  // 1200 > 1000: frame 0 goes
  EXPECT_EQ(a.pending(), 2u);
  EXPECT_EQ(a.pending_bytes(), 800u);
  EXPECT_EQ(a.take_over_bytes(), std::vector<std::uint64_t>{0});
  EXPECT_TRUE(a.take_closed().empty());  // given up, not written
  a.add_payload(0, payload(400));  // a late part of a frame given up: ignored
  EXPECT_EQ(a.pending_bytes(), 800u);
  // One frame alone beyond the cap (a peer that never ends it) is given up too.
  a.add_payload(3, payload(5000));
  EXPECT_EQ(a.pending(), 0u);
  EXPECT_EQ(a.pending_bytes(), 0u);
  EXPECT_EQ(a.counters().discarded, 4u);
  // Completed frames release their bytes.
  a.add_payload(4, payload(100));
  std::string why;
  a.end_of_frame(0, 4, 0, 1, false, &why);
  a.end_of_frame(1, 4, 0, 0, false, &why);
  EXPECT_EQ(a.pending_bytes(), 0u);
  EXPECT_EQ(a.counters().completed, 1u);
}

namespace {

class Harness {
 public:
  Harness() : router_(ctx_, zmq::socket_type::router) {
    router_.bind("inproc://hostile-" + std::to_string(reinterpret_cast<std::uintptr_t>(this)));
    ingest_ = std::make_unique<Ingest>(
        router_, 16, [this](const std::string& why) { rejected.push_back(why); },
        [this](std::shared_ptr<const RunConfig>, CompleteFrame f) { delivered.push_back(std::move(f)); });
  }
  wire::Header header(std::uint32_t rank) const { return povstream::test::header_of_run(5, rank); }
  void handle(const wire::Header& h, const std::string* bulk = nullptr) {
    std::vector<zmq::message_t> parts;
    parts.emplace_back(std::string("id"));
    parts.emplace_back(h.SerializeAsString());
    if (bulk) parts.emplace_back(bulk->data(), bulk->size());
    ingest_->handle(parts);
  }
  void mask(std::uint64_t frame, std::uint32_t patch, const std::string& bytes, int x,
            bool unchanged = false) {
    auto h = header(0);
    auto* p = h.mutable_payload();
    p->set_frame(frame);
    p->set_kind(wire::PAYLOAD_KIND_CELLFIELD);
    p->set_patch(patch);
    p->set_encoding(wire::ENCODING_BITMASK);
    p->set_type(wire::VALUE_TYPE_UINT8);
    p->set_components(1);
    auto* b = p->mutable_box();
    b->set_xlo(x), b->set_ylo(1), b->set_zlo(1), b->set_xhi(x), b->set_yhi(1), b->set_zhi(1);
    p->set_digest(wire::cell_mask_digest(wire::ENCODING_BITMASK,
                                         reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
    p->set_unchanged(unchanged);
    handle(h, &bytes);
  }
  std::vector<std::string> rejected;
  std::vector<CompleteFrame> delivered;
  Ingest& ingest() { return *ingest_; }

 private:
  zmq::context_t ctx_{1};
  zmq::socket_t router_;
  std::unique_ptr<Ingest> ingest_;
};

}  // namespace

TEST(Hostile, TheMaskStoreIsCappedPerRank) {
  Harness h;
  auto hi = h.header(0);
  hi.mutable_hello()->set_size(1);
  h.handle(hi);
  const std::string one("\x01", 1);
  // `unchanged` pieces the server never had are refused and stored nowhere: they do not count.
  for (std::uint32_t patch = 0; patch < kMaxMasksPerRank; ++patch) h.mask(50, 100000 + patch, "", 1, true);
  EXPECT_EQ(h.ingest().frames_discarded(), 1u);
  // Before the configuration nothing can be checked against it: pieces of one cell each, each a new key.
  for (std::uint32_t patch = 0; patch < kMaxMasksPerRank; ++patch) h.mask(0, patch, one, 1);
  EXPECT_EQ(h.ingest().frames_discarded(), 1u);
  h.mask(0, std::uint32_t(kMaxMasksPerRank), one, 1);  // one piece too many: the frame is given up
  EXPECT_EQ(h.ingest().frames_discarded(), 2u);
  h.mask(1, 3, one, 1);  // a piece it has: still accepted
  EXPECT_EQ(h.ingest().frames_discarded(), 2u);
  EXPECT_TRUE(h.rejected.empty());
}

TEST(Hostile, AHelloOfTwoToThe31RanksAllocatesNothingPerRank) {
  Harness h;
  auto hi = h.header(0);
  hi.mutable_hello()->set_size((1u << 31) - 1);
  h.handle(hi);
  ASSERT_EQ(h.rejected.size(), 1u);
  EXPECT_NE(h.rejected[0].find("more than this server serves"), std::string::npos) << h.rejected[0];
  // The run was not taken: a real one can still say hello.
  hi.mutable_hello()->set_size(1);
  h.handle(hi);
  EXPECT_EQ(h.rejected.size(), 1u);
}

TEST(Hostile, AConfigWhoseStringsWouldBreakTheSceneIsRefusedAndCounted) {
  Harness h;
  auto hi = h.header(0);
  hi.mutable_hello()->set_size(1);
  h.handle(hi);
  auto c = h.header(0);
  *c.mutable_config() = wire_config();
  c.mutable_config()->set_parameter_text("povray { resource { file \"../../../x.inc\"; } }");
  h.handle(c);
  ASSERT_EQ(h.rejected.size(), 1u);
  EXPECT_NE(h.rejected[0].find("config from rank 0: the standard include \"../../../x.inc\""),
            std::string::npos)
      << h.rejected[0];
}

// --- NaN, infinities and absurd objects: written, counted, parsed by POV-Ray
// ------------------------------------

namespace {

using Record = povstream::test::ObjectRecord;
constexpr auto sphere = povstream::test::sphere_record;

template <class T>
Payload bulk_payload(Payload p, const std::vector<T>& values) {
  p.bulk = std::make_shared<zmq::message_t>(values.data(), values.size() * sizeof(T));
  return p;
}

Payload mask_payload(int sub, const config::CellBox& box, const std::vector<std::uint8_t>& mask) {
  std::vector<std::uint8_t> bytes;
  Payload p = gridded(PayloadKind::Surface, 0, sub, box.lo, box.hi);
  p.encoding = wire::encode_cell_mask(mask.data(), mask.size(), bytes);
  p.type = ValueType::UInt8;
  return bulk_payload(p, bytes);
}

int povray_parse(const fs::path& out, std::uint64_t frame, std::string* log) {
  const std::string cmd =
      "cd '" + out.string() +
      "' && '" POVRAY_EXECUTABLE "' -D +W16 +H16 Declare=timestep=" + std::to_string(frame) +
      " +ICam0.pov +Oparse.png > parse.log 2>&1 < /dev/null";
  const int status = std::system(cmd.c_str());
  *log = povstream::scene::read_file((out / "parse.log").string());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

TEST(Hostile, FramesOfNaNInfinitiesAndAbsurdObjectsAreWrittenCountedAndParsedByPovray) {
  TempDir dir;
  FrameWriter writer(dir.path().string());
  const auto run = run_config();
  const config::CellBox domain{{1, 1, 1}, {8, 6, 4}};
  const std::size_t cells = 8 * 6 * 4;
  CompleteFrame f;
  f.frame = 0;
  // DensField: NaN, infinities, values far outside the range, the largest double.
  std::vector<double> dens(cells, 0.5);
  dens[0] = kNaN, dens[1] = kInf, dens[2] = -kInf, dens[3] = 1e308, dens[4] = -1e308, dens[5] = 5e-324;
  f.payloads[PayloadKind::DensField].push_back(
      bulk_payload(gridded(PayloadKind::DensField, 0, 0, domain.lo, domain.hi), dens));
  f.payloads[PayloadKind::DensField].back().type = ValueType::Float64;
  // Objects a hostile client sends: NaN position, infinite size, non-unit quaternion, huge size and
  // position, a zero quaternion, duplicate ids; and two good ones.
  std::vector<Record> objects{sphere(1, 2, 2, 2), sphere(2, 6, 4, 2)};
  Record r = sphere(3, kNaN, 1, 1);
  objects.push_back(r);
  r = sphere(4, 1, 1, 1), r[rec::kSize] = kInf, objects.push_back(r);
  r = sphere(5, 1, 1, 1), r[rec::kRotation] = 2, objects.push_back(r);
  r = sphere(6, 1, 1, 1), r[rec::kSize] = 1e300, objects.push_back(r);
  r = sphere(7, 1e200, 1, 1), objects.push_back(r);
  r = sphere(8, 1, 1, 1), r[rec::kForce] = 1e300, objects.push_back(r);
  r = sphere(9, 1, 1, 1), r[rec::kRotation] = 0, objects.push_back(r);
  r = sphere(1, 3, 3, 3), objects.push_back(r);  // id 1 again
  r = sphere(10, 1, 1, 1), r[rec::kShape] = 7, objects.push_back(r);
  // An id whose 64 bits spell a NaN as a double is an id like any other: drawn.
  objects.push_back(sphere(0xfff8000000000000ull, 4, 3, 2));
  r = sphere(11, 1, 1, 1), r[rec::kSize] = -1, objects.push_back(r);
  Payload op = records(PayloadKind::Objects, objects.size());
  op.type = ValueType::Float64;
  op.components = int(rec::kDoubles);
  f.payloads[PayloadKind::Objects].push_back(bulk_payload(op, objects));
  // The free surface: every cell in the band, half the domain liquid, with NaN, infinities and absurd
  // fill levels, and normals of NaN and infinities.
  std::vector<float> fill(cells), normals(3 * cells);
  std::vector<std::uint8_t> liquid(cells), band(cells, 1);
  for (std::size_t i = 0; i < cells; ++i) {
    const std::size_t x = i % 8;
    fill[i] = x < 4 ? 1.f : 0.f;
    liquid[i] = x < 4;
    normals[3 * i] = 1.f;
  }
  fill[3] = std::nanf(""), fill[11] = float(kInf), fill[19] = -float(kInf), fill[27] = 3e38f,
  fill[35] = -3e38f;
  normals[3 * 3] = std::nanf(""), normals[3 * 11 + 1] = float(kInf), normals[3 * 12] = -float(kInf);
  f.payloads[PayloadKind::Surface].push_back(mask_payload(wire::SURFACE_PART_LIQUID, domain, liquid));
  f.payloads[PayloadKind::Surface].push_back(mask_payload(wire::SURFACE_PART_BAND, domain, band));
  f.payloads[PayloadKind::Surface].push_back(mask_payload(wire::SURFACE_PART_NORMAL_BAND, domain, band));
  Payload values = records(PayloadKind::Surface, cells);
  values.sub = wire::SURFACE_PART_VALUES;
  f.payloads[PayloadKind::Surface].push_back(bulk_payload(values, fill));
  Payload nv = records(PayloadKind::Surface, cells);
  nv.sub = wire::SURFACE_PART_NORMALS;
  nv.components = 3;
  f.payloads[PayloadKind::Surface].push_back(bulk_payload(nv, normals));
  for (const auto& [kind, list] : f.payloads)
    for (const auto& p : list) ASSERT_EQ(check_placement(*run, p), "") << kind_name(kind);

  WrittenFrame w = writer.write(*run, f);
  writer.commit(*run, w);
  std::string problems;
  for (const auto& p : w.problems) problems += p + "\n";
  EXPECT_NE(problems.find("1 NaN values written as 0"), std::string::npos) << problems;
  EXPECT_NE(problems.find("record 2: position[0] is nan"), std::string::npos) << problems;
  EXPECT_NE(problems.find("record 3: size[0] is inf"), std::string::npos) << problems;
  EXPECT_NE(problems.find("record 4: rotation quaternion of norm 2"), std::string::npos) << problems;
  EXPECT_NE(problems.find("record 5: size[0] is 1"), std::string::npos) << problems;
  EXPECT_NE(problems.find("record 6: position[0] is 9.9"), std::string::npos) << problems;
  EXPECT_NE(problems.find("record 7: force[0] is 1"), std::string::npos) << problems;
  std::size_t absurd = 0;
  for (auto at = problems.find("(absurd: beyond 1000000000000)"); at != std::string::npos;
       at = problems.find("(absurd: beyond 1000000000000)", at + 1))
    ++absurd;
  EXPECT_EQ(absurd, 3u) << problems;
  EXPECT_NE(problems.find("record 8: rotation quaternion of norm 0"), std::string::npos) << problems;
  EXPECT_NE(problems.find("1 more object records refused"), std::string::npos) << problems;
  EXPECT_NE(problems.find("3 fill levels were NaN or infinite (gas)"), std::string::npos) << problems;
  EXPECT_NE(problems.find("3 normals were NaN or infinite"), std::string::npos) << problems;

  const std::string objects_inc = povstream::scene::read_file((dir.path() / "dat/Objects_0.inc").string());
  EXPECT_NE(objects_inc.find("1 duplicate record(s) of 1 id(s)"), std::string::npos) << objects_inc;
  EXPECT_NE(objects_inc.find("// object 2: sphere"), std::string::npos);
  EXPECT_NE(objects_inc.find("// object 18444492273895866368: sphere"), std::string::npos) << objects_inc;
  for (const char* bad : {"nan", "inf", "e+300", "e+200"})
    EXPECT_EQ(objects_inc.find(bad), std::string::npos) << bad << " in\n" << objects_inc;
  const std::string surface_inc =
      povstream::scene::read_file((dir.path() / "dat/FreeSurface_0.inc").string());
  EXPECT_NE(surface_inc.find("mesh2"), std::string::npos);
  EXPECT_EQ(surface_inc.find("nan"), std::string::npos);
  EXPECT_EQ(surface_inc.find("inf"), std::string::npos);

  std::string log;
  EXPECT_EQ(povray_parse(dir.path(), 0, &log), 0) << log;
}

// A user resource whose name holds a line break (a bare value inside parentheses may span lines) does not
// turn the rest of its name into SDL: the comment that shows it stays one line.
TEST(Hostile, AResourceNameWithALineBreakStaysInItsComment) {
  const config::PovrayConfig c = config::load_povray(
      config::ParameterFile::parse("povray { resource { file (a\n#declare X = 1); } }", "x.prm"),
      config::Domain{{8, 6, 4}, 1.0});
  ASSERT_EQ(c.resources.size(), 1u);
  ASSERT_NE(c.resources[0].file.find('\n'), std::string::npos)
      << "the parser no longer allows it: the test is moot";
  const std::string g = povstream::scene::globals_inc(c);
  EXPECT_NE(g.find("#include \"res/resource0.inc\" // (a?#declare X = 1)\n"), std::string::npos) << g;
  EXPECT_EQ(g.find("\n#declare X"), std::string::npos) << g;
}
