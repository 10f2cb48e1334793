// Rigid objects (put_objects): records in the documented layout, every uint64 id exact, invalid objects
// rejected with their cause while the rest travel, and misuse.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "adaptor_support.hpp"
#include "povstream/wire/object_record.hpp"

using namespace povstream::adaptor::test;
using namespace std::chrono;
namespace rec = povstream::wire::object_record;

namespace {

struct ObjectPayload {
  povstream::wire::Payload p;
  std::vector<double> values;
};

std::vector<ObjectPayload> object_payloads(const std::vector<std::vector<std::string>>& msgs) {
  std::vector<ObjectPayload> out;
  for (const auto& m : msgs) {
    const auto h = header_of(m[0]);
    if (!h.has_payload() || h.payload().kind() != povstream::wire::PAYLOAD_KIND_OBJECTS) continue;
    ObjectPayload o{h.payload(), {}};
    EXPECT_EQ(m.size(), 2u);
    if (m.size() == 2) {
      o.values.resize(m[1].size() / sizeof(double));
      std::memcpy(o.values.data(), m[1].data(), o.values.size() * sizeof(double));
      EXPECT_EQ(m[1].size() % sizeof(double), 0u);
    }
    out.push_back(std::move(o));
  }
  return out;
}

}  // namespace

// Records of 22 doubles, one payload per call, patch = the call's number in the frame; the layout of
// povstream.proto, the quaternion normalized.
TEST(AdaptorObjects, RecordsTravelToARealServerInTheDocumentedLayout) {
  FakeServer server;
  TempDir dir;
  auto a = open_adaptor(dir, server.endpoint());
  povstream_object box = sphere(1ull << 52, 1.5, 2.5, 3.5);
  box.shape = POVSTREAM_BOX;
  box.vis_type = 0;
  box.size[0] = 1, box.size[1] = 2, box.size[2] = 3;
  const double s = 1.0005;  // within the tolerance: normalized
  box.rotation[0] = s * std::cos(0.3), box.rotation[3] = s * std::sin(0.3);
  povstream_object plane = sphere(9, 0, 0, 1);
  plane.shape = POVSTREAM_PLANE;
  plane.size[0] = std::nan("");  // unused by a plane: ignored, travels as 0
  const povstream_object first[2] = {sphere(7, 4, 3, 2), box};
  for (int step = 0; step < 10; step += 5) {
    ASSERT_TRUE(a->begin_frame(step));
    EXPECT_EQ(a->put_objects(first, 2), 0u);
    EXPECT_EQ(a->put_objects(&plane, 1), 0u);
    EXPECT_EQ(a->put_objects(nullptr, 0), 0u) << "nothing to put: nothing sent";
    EXPECT_EQ(a->last_objects_error(), "");
    EXPECT_EQ(a->end_frame(), povstream::FrameStatus::Ok);
  }
  a->close();
  EXPECT_EQ(a->stats().frames_delivered, 2u);
  EXPECT_EQ(a->stats().objects_rejected, 0u);
  const auto got = object_payloads(server.messages());
  ASSERT_EQ(got.size(), 4u);
  for (std::size_t k = 0; k < got.size(); ++k) {
    const auto& p = got[k].p;
    EXPECT_EQ(p.frame(), k / 2);
    EXPECT_EQ(p.item(), 0u);
    EXPECT_EQ(p.patch(), k % 2) << "the call's number within the frame";
    EXPECT_EQ(p.encoding(), povstream::wire::ENCODING_RAW);
    EXPECT_EQ(p.type(), povstream::wire::VALUE_TYPE_FLOAT64);
    EXPECT_EQ(p.components(), 22u);
    ASSERT_EQ(p.extent_case(), povstream::wire::Payload::kRecords);
    EXPECT_EQ(p.records(), k % 2 == 0 ? 2u : 1u);
    ASSERT_EQ(got[k].values.size(), 22u * p.records());
  }
  const auto& v = got[0].values;
  EXPECT_EQ(rec::get_id(v.data()), 7u) << "the id's bits in slot 0";
  const std::vector<double> want_sphere = {1, 1,    0.5, 0, 0, 4, 3,     2, 1,  0, 0,
                                           0, 0.25, 0,   0, 0, 0, 0.125, 1, -2, 3};
  EXPECT_EQ(std::vector<double>(v.begin() + 1, v.begin() + 22), want_sphere);
  const double* b = v.data() + 22;
  EXPECT_EQ(rec::get_id(b), 1ull << 52);
  EXPECT_EQ(b[1], 2.0);
  EXPECT_EQ(b[2], 0.0);
  EXPECT_EQ(std::vector<double>(b + 3, b + 9), (std::vector<double>{1, 2, 3, 1.5, 2.5, 3.5}));
  EXPECT_NEAR(b[9], std::cos(0.3), 1e-15);
  EXPECT_NEAR(b[12], std::sin(0.3), 1e-15);
  EXPECT_NEAR(b[9] * b[9] + b[12] * b[12], 1.0, 1e-15);
  const auto& pl = got[1].values;
  EXPECT_EQ(pl[1], 5.0);
  EXPECT_EQ(std::vector<double>(pl.begin() + 3, pl.begin() + 6), (std::vector<double>{0, 0, 0}));
}

// Every uint64 is an id (mesa_pd puts the owning rank into a UID's top bits): each travels as its 64 bits,
// 2^53 and 2^53 + 1 (one double) as two ids, ids whose bits spell a NaN or an infinity as ids.
TEST(AdaptorObjects, EveryUint64IdTravelsExactly) {
  FakeServer server;
  TempDir dir;
  auto a = open_adaptor(dir, server.endpoint());
  const std::vector<std::uint64_t> ids = {0,
                                          1ull << 53,
                                          (1ull << 53) + 1,
                                          (1ull << 63) | 5,
                                          0x7ff0000000000000ull,  // +inf as a double
                                          0x7ff8000000000001ull,  // a NaN
                                          ~0ull};
  std::vector<povstream_object> objs;
  for (std::uint64_t id : ids) objs.push_back(sphere(id, 1, 1, 1));
  ASSERT_TRUE(a->begin_frame(0));
  EXPECT_EQ(a->put_objects(objs.data(), objs.size()), 0u) << a->last_objects_error();
  EXPECT_EQ(a->end_frame(), povstream::FrameStatus::Ok);
  a->close();
  EXPECT_EQ(a->stats().objects_rejected, 0u);
  const auto got = object_payloads(server.messages());
  ASSERT_EQ(got.size(), 1u);
  ASSERT_EQ(got[0].values.size(), ids.size() * rec::kDoubles);
  for (std::size_t i = 0; i < ids.size(); ++i)
    EXPECT_EQ(rec::get_id(got[0].values.data() + i * rec::kDoubles), ids[i]) << i;
}

// Every kind of bad object is refused on the rank with its index, id and cause, counted, and the valid
// ones of the same call still travel; the frame is not dropped.
TEST(AdaptorObjects, InvalidObjectsAreRejectedCountedAndNamedTheRestTravel) {
  FakeServer server;
  TempDir dir;
  auto a = open_adaptor(dir, server.endpoint());
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<povstream_object> objs;
  std::vector<std::string> causes;
  auto bad = [&](povstream_object o, const std::string& cause) {
    objs.push_back(o);
    causes.push_back(cause);
  };
  objs.push_back(sphere(1, 1, 1, 1));  // valid
  causes.push_back("");
  auto o = sphere(2, 1, 1, 1);
  o.position[1] = std::nan("");
  bad(o, "position[1] is nan");
  o = sphere(3, 1, 1, 1);
  o.force[2] = -inf;
  bad(o, "force[2] is -inf");
  o = sphere(4, 1, 1, 1);
  o.shape = 9;
  bad(o, "unknown shape 9");
  o = sphere(5, 1, 1, 1);
  o.size[0] = 0;
  bad(o, "size[0] is 0 (must be positive)");
  o = sphere(6, 1, 1, 1);
  o.rotation[0] = 1.01;
  bad(o, "has norm 1.01");
  o = sphere(7, 1, 1, 1);
  o.velocity[0] = inf;
  bad(o, "velocity[0] is inf");
  o = sphere(8, 1, 1, 1);
  o.vis_type = -1;
  bad(o, "vis_type -1 is negative (0 = none)");
  o = sphere(10, 1, 1, 1);
  o.shape = POVSTREAM_CAPSULE;
  o.size[1] = 0;  // a capsule without a cylindrical part: a sphere, valid
  objs.push_back(o);
  causes.push_back("");
  o = sphere(11, 1, 1, 1);
  o.shape = POVSTREAM_BOX;
  o.size[1] = 1, o.size[2] = -1;
  bad(o, "size[2] is -1 (must be positive)");
  o = sphere(12, 1, 1, 1);
  o.rotation[2] = std::nan("");
  bad(o, "rotation[2] is nan");

  testing::internal::CaptureStderr();
  ASSERT_TRUE(a->begin_frame(0));
  EXPECT_EQ(a->put_objects(objs.data(), objs.size()), 9u);
  const std::string err = a->last_objects_error();
  EXPECT_EQ(a->end_frame(), povstream::FrameStatus::Ok) << "a rejected object does not cost the frame";
  EXPECT_EQ(a->stats().objects_rejected, 9u);
  const std::string log = testing::internal::GetCapturedStderr();
  // Eight named, the ninth counted.
  const auto lines = lines_with(err, "put_objects: object ");
  ASSERT_EQ(lines.size(), 8u) << err;
  std::size_t line = 0;
  for (std::size_t i = 0; i < objs.size() && line < 8; ++i) {
    if (causes[i].empty()) continue;
    EXPECT_NE(lines[line].find("[povstream adaptor rank 0] put_objects: object " + std::to_string(i) +
                               " (id " + std::to_string(objs[i].id) + ") rejected: "),
              std::string::npos)
        << lines[line];
    EXPECT_NE(lines[line].find(causes[i]), std::string::npos) << lines[line];
    ++line;
  }
  EXPECT_NE(err.find("... and 1 more objects rejected"), std::string::npos) << err;
  EXPECT_EQ(lines_with(log, "9 object(s) rejected (9 so far)").size(), 1u) << log;

  // The next call without bad objects clears the error.
  ASSERT_TRUE(a->begin_frame(5));
  EXPECT_EQ(a->put_objects(objs.data(), 1), 0u);
  EXPECT_EQ(a->last_objects_error(), "");
  a->end_frame();
  a->close();
  EXPECT_EQ(a->stats().frames_delivered, 2u);
  const auto got = object_payloads(server.messages());
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].p.records(), 2u) << "the valid ones of the call";
  EXPECT_EQ(rec::get_id(got[0].values.data()), 1u);
  EXPECT_EQ(rec::get_id(got[0].values.data() + 22), 10u);
  EXPECT_EQ(got[1].p.records(), 1u);
}

TEST(AdaptorObjects, CallsOutsideAFrameOrWithoutObjectsAreErrors) {
  TempDir dir;
  auto a = open_adaptor(dir, unused_endpoint());
  const povstream_object o = sphere(1, 1, 1, 1);
  EXPECT_THROW(a->put_objects(&o, 1), povstream::AdaptorError);
  ASSERT_TRUE(a->begin_frame(0));
  try {
    a->put_objects(nullptr, 3);
    FAIL() << "took NULL objects";
  } catch (const povstream::AdaptorError& e) {
    EXPECT_NE(std::string(e.what()).find("objects is NULL with count 3"), std::string::npos) << e.what();
  }
  a->end_frame();
}
