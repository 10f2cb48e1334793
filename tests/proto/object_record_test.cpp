// The object record's rules (wire/object_record.hpp), which the adaptor applies to a solver's objects
// (Source::Object) and the server to the records it reads (Source::Record): one table, so both sides
// refuse the same objects; ok() and why() never disagree; each side keeps its wording.
#include "povstream/wire/object_record.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace povstream::wire::object_record {
namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

// An object as a solver fills in the C API's povstream_object (the fields apart, ints for shape and vis
// type), and the record the adaptor makes of it (unused sizes 0; the quaternion as given, unnormalized).
struct Object {
  int shape = kShapeSphere, vis_type = 1;
  double size[3] = {1, 0, 0};
  double position[3] = {4, 5, 6};
  double rotation[4] = {1, 0, 0, 0};
  double velocity[3] = {0.1, 0, 0};
  double angular_velocity[3] = {0, 0, 0.01};
  double force[3] = {0, -1, 0};

  Fields fields() const {
    return {double(shape), double(vis_type), size, position, rotation, velocity, angular_velocity, force};
  }
  std::array<double, kDoubles> record() const {
    std::array<double, kDoubles> r{};
    put_id(r.data(), 42);
    r[kShape] = shape;
    r[kVisType] = vis_type;
    const ShapeRule* rule = shape_rule(shape);
    for (int i = 0; i < 3; ++i) {
      r[kSize + i] = rule && i < rule->sizes ? size[i] : 0.0;
      r[kPosition + i] = position[i];
      r[kVelocity + i] = velocity[i];
      r[kAngularVelocity + i] = angular_velocity[i];
      r[kForce + i] = force[i];
    }
    for (int i = 0; i < 4; ++i) r[kRotation + i] = rotation[i];
    return r;
  }
};

struct Verdict {
  bool ok;
  std::string why;
};
Verdict check(const Fields& f, Source source) {
  double norm = 0;
  const bool ok = object_record::ok(f, source, &norm);
  std::string why = object_record::why(f, source);
  EXPECT_EQ(ok, why.empty()) << "ok() and why() disagree: " << why;
  if (ok) {
    EXPECT_LE(std::fabs(norm - 1), kQuaternionTolerance);
  }
  return {ok, why};
}

// The adaptor's verdict on the object and the server's on its record.
struct Both {
  Verdict adaptor, server;
};
Both check_both(const Object& o) {
  const auto r = o.record();
  return {check(o.fields(), Source::Object), check(of_record(r.data()), Source::Record)};
}

void expect_refused(const Object& o, const std::string& adaptor_says, const std::string& server_says) {
  const Both b = check_both(o);
  EXPECT_FALSE(b.adaptor.ok);
  EXPECT_FALSE(b.server.ok);
  EXPECT_NE(b.adaptor.why.find(adaptor_says), std::string::npos) << b.adaptor.why;
  EXPECT_NE(b.server.why.find(server_says), std::string::npos) << b.server.why;
}

void expect_accepted(const Object& o) {
  const Both b = check_both(o);
  EXPECT_TRUE(b.adaptor.ok) << b.adaptor.why;
  EXPECT_TRUE(b.server.ok) << b.server.why;
}

TEST(ObjectRecordRules, BothSidesRefuseTheSameBadObjectsEachInItsWording) {
  expect_accepted(Object{});

  Object o;
  o.rotation[0] = 1.01;  // not a unit quaternion
  expect_refused(o, "rotation <1.01, 0, 0, 0> has norm 1.01 (a unit quaternion w, x, y, z within 1e-3)",
                 "rotation quaternion of norm 1.01 (a unit quaternion within 1e-3)");
  o = Object{};
  o.rotation[0] = o.rotation[1] = 0;  // no rotation at all
  expect_refused(o, "has norm 0", "rotation quaternion of norm 0");

  o = Object{};
  o.shape = kShapeBox, o.size[1] = 1, o.size[2] = -1;  // a negative size
  expect_refused(o, "size[2] is -1 (must be positive)", "size of a box is not positive");
  o = Object{};
  o.size[0] = 0;  // a sphere of radius 0
  expect_refused(o, "size[0] is 0 (must be positive)", "size of a sphere is not positive");
  o = Object{};
  o.shape = kShapeCylinder, o.size[1] = 0;  // a cylinder of length 0
  expect_refused(o, "size[1] is 0 (must be positive)", "size of a cylinder is not positive");
  o = Object{};
  o.shape = kShapeCapsule, o.size[1] = -0.5;
  expect_refused(o, "size[1] is -0.5 (must be zero or positive)", "size of a capsule is not positive");

  o = Object{};
  o.position[1] = kNaN;  // a NaN
  expect_refused(o, "position[1] is nan", "position[1] is nan");
  o = Object{};
  o.force[2] = -kInf;
  expect_refused(o, "force[2] is -inf", "force[2] is -inf");
  o = Object{};
  o.angular_velocity[0] = kInf;
  expect_refused(o, "angular_velocity[0] is inf", "angular velocity[0] is inf");
  o = Object{};
  o.size[0] = kInf;
  expect_refused(o, "size[0] is inf", "size[0] is inf");

  for (int shape : {0, 6, 9, -1}) {  // unknown shapes
    o = Object{};
    o.shape = shape;
    const std::string n = std::to_string(shape);
    expect_refused(o, "unknown shape " + n + " (1 sphere, 2 box, 3 capsule, 4 cylinder, 5 plane)",
                   "unknown shape " + n + " (1 sphere, 2 box, 3 capsule, 4 cylinder, 5 plane)");
  }
  o = Object{};
  o.vis_type = -1;
  expect_refused(o, "vis_type -1 is negative (0 = none)", "vis type -1 is not a PovVisType id");
}

TEST(ObjectRecordRules, WhatIsValidIsValidOnBothSides) {
  Object o;
  o.rotation[0] = 1.0005;  // within the tolerance
  expect_accepted(o);
  o = Object{};
  o.shape = kShapeCapsule, o.size[1] = 0;  // a capsule without a cylindrical part: a sphere
  expect_accepted(o);
  o = Object{};
  o.shape = kShapePlane, o.size[0] = -3;  // a plane reads no size
  expect_accepted(o);
  o = Object{};
  o.shape = kShapeBox, o.size[0] = 1, o.size[1] = 2, o.size[2] = 3;
  expect_accepted(o);
  o = Object{};
  o.vis_type = 0;  // none: the default texture
  expect_accepted(o);
}

// What only a record can hold: a shape or vis type that is no integer, and a value in a size slot its
// shape does not use (an object's unused sizes are not read and travel as 0; a record's are values).
TEST(ObjectRecordRules, ARecordIsRefusedForWhatNoObjectCanHold) {
  const Object o;
  auto refused = [&](std::size_t slot, double v, const std::string& says) {
    auto r = o.record();
    r[slot] = v;
    const Verdict d = check(of_record(r.data()), Source::Record);
    EXPECT_FALSE(d.ok) << slot_name(slot) << " = " << v;
    EXPECT_NE(d.why.find(says), std::string::npos) << d.why;
  };
  refused(kShape, 1.5, "unknown shape 1.5");
  refused(kShape, kNaN, "unknown shape nan");
  refused(kVisType, 0.5, "vis type 0.5 is not a PovVisType id");
  refused(kVisType, 2147483648.0, "vis type 2147483648 is not a PovVisType id");
  refused(kSize + 1, kNaN, "size[1] is nan");

  Object unused = o;
  unused.size[1] = kNaN;  // a sphere's unused size: not read on the rank
  EXPECT_TRUE(check(unused.fields(), Source::Object).ok);
  EXPECT_TRUE(check_both(unused).server.ok) << "the adaptor sends it as 0";
}

// Every slot of every shape set to each awkward value, one at a time: the adaptor's verdict on the object
// is the server's on the record the adaptor writes of it, and ok() agrees with why() on both.
TEST(ObjectRecordRules, AdaptorAndServerAgreeOnEverySingleFault) {
  const std::vector<double> values{0, -0.0, 1,   -1,   0.5,  1e-300, 1.0005, 1.01,
                                   2, 7,    1e6, kNaN, kInf, -kInf,  -5e-324};
  int refused = 0, accepted = 0;
  for (const ShapeRule& shape : kShapeRules) {
    Object base;
    base.shape = shape.number;
    for (int i = 0; i < 3; ++i) base.size[i] = i < shape.sizes ? 1.5 : 0;
    expect_accepted(base);
    // The fields of an object a solver can set, each as a pointer into a copy.
    for (int field = 0; field < 6; ++field)
      for (int i = 0; i < (field == 2 ? 4 : 3); ++i)
        for (double v : values) {
          Object o = base;
          double* targets[] = {o.size, o.position, o.rotation, o.velocity, o.angular_velocity, o.force};
          targets[field][i] = v;
          const Both b = check_both(o);
          EXPECT_EQ(b.adaptor.ok, b.server.ok)
              << shape.name << ": field " << field << "[" << i << "] = " << v << ": adaptor '"
              << b.adaptor.why << "', server '" << b.server.why << "'";
          (b.adaptor.ok ? accepted : refused)++;
        }
    for (int v : {-2, -1, 0, 1, 5, 6, 1000}) {
      Object o = base;
      o.vis_type = v;
      EXPECT_EQ(check_both(o).adaptor.ok, check_both(o).server.ok) << "vis type " << v;
      o = base;
      o.shape = v;
      EXPECT_EQ(check_both(o).adaptor.ok, check_both(o).server.ok) << "shape " << v;
    }
  }
  EXPECT_GT(refused, 0);
  EXPECT_GT(accepted, 0);
}

TEST(ObjectRecordRules, ShapesAreNumberedAsTheRecordSaysAndNamed) {
  for (int n = 1; n <= kShapeCount; ++n) {
    ASSERT_NE(shape_rule(n), nullptr);
    EXPECT_EQ(shape_rule(n)->number, n);
  }
  EXPECT_STREQ(shape_rule(kShapeCapsule)->name, "capsule");
  EXPECT_EQ(shape_rule(kShapeCapsule)->may_be_zero, 1);
  EXPECT_EQ(shape_rule(kShapeBox)->sizes, 3);
  EXPECT_EQ(shape_rule(kShapePlane)->sizes, 0);
  EXPECT_EQ(shape_rule(0), nullptr);
  EXPECT_EQ(shape_rule(kShapeCount + 1), nullptr);
  EXPECT_EQ(shape_rule(2.5), nullptr);
  EXPECT_EQ(slot_name(kVisType), "vis type");
  EXPECT_EQ(slot_name(kRotation + 3), "rotation[3]");
  EXPECT_EQ(slot_name(kAngularVelocity + 1), "angular velocity[1]");
}

}  // namespace
}  // namespace povstream::wire::object_record
