#include "povstream/wire/object_record.hpp"

#include <cmath>
#include <cstdio>
#include <iterator>

namespace povstream::wire::object_record {
namespace {

// An object's numbers as a solver would write them; a record's exactly (it may be any double).
std::string number(double v, Source source) {
  char buf[32];
  std::snprintf(buf, sizeof buf, source == Source::Object ? "%.9g" : "%.17g", v);
  return buf;
}

// An object's shape and vis type are C ints: their digits, whatever their size.
std::string integer(double v, Source source) {
  if (source == Source::Record) return number(v, source);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0f", v);
  return buf;
}

std::string not_finite(double v, Source source) {
  if (source == Source::Record) return number(v, source);
  return std::isnan(v) ? "nan" : v > 0 ? "inf" : "-inf";
}

// "1e-3" for a power of ten, as the documentation writes the tolerance.
std::string tolerance() {
  const long e = std::lround(std::log10(kQuaternionTolerance));
  if (std::pow(10.0, double(e)) == kQuaternionTolerance) return "1e" + std::to_string(e);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", kQuaternionTolerance);
  return buf;
}

std::string shape_list() {
  std::string s;
  for (const ShapeRule& r : kShapeRules)
    s += (s.empty() ? "" : ", ") + std::to_string(r.number) + " " + r.name;
  return s;
}

}  // namespace

std::string slot_name(std::size_t slot) {
  static const struct {
    std::size_t at;
    const char* name;
  } fields[] = {{kId, "id"},
                {kShape, "shape"},
                {kVisType, "vis type"},
                {kSize, "size"},
                {kPosition, "position"},
                {kRotation, "rotation"},
                {kVelocity, "velocity"},
                {kAngularVelocity, "angular velocity"},
                {kForce, "force"}};
  std::size_t k = 0;
  while (k + 1 < std::size(fields) && fields[k + 1].at <= slot) ++k;
  const bool vector = slot > kVisType;
  return std::string(fields[k].name) + (vector ? "[" + std::to_string(slot - fields[k].at) + "]" : "");
}

std::string why(const Fields& f, Source source) {
  const bool object = source == Source::Object;
  const ShapeRule* shape = shape_rule(f.shape);
  if (!shape) return "unknown shape " + integer(f.shape, source) + " (" + shape_list() + ")";
  if (!vis_type_ok(f.vis_type))
    return object ? "vis_type " + integer(f.vis_type, source) + " is negative (0 = none)"
                  : "vis type " + number(f.vis_type, source) + " is not a PovVisType id";

  // In the record's order; an object names its values as the C API's povstream_object does.
  const struct {
    const double* values;
    int count;
    std::size_t slot;
    const char* object_name;
  } vectors[] = {{f.size, object ? shape->sizes : 3, kSize, "size"},
                 {f.position, 3, kPosition, "position"},
                 {f.rotation, 4, kRotation, "rotation"},
                 {f.velocity, 3, kVelocity, "velocity"},
                 {f.angular_velocity, 3, kAngularVelocity, "angular_velocity"},
                 {f.force, 3, kForce, "force"}};
  for (const auto& v : vectors)
    for (int i = 0; i < v.count; ++i)
      if (!std::isfinite(v.values[i]))
        return (object ? v.object_name + ("[" + std::to_string(i) + "]") : slot_name(v.slot + i)) + " is " +
               not_finite(v.values[i], source);

  for (int i = 0; i < shape->sizes; ++i) {
    const double s = f.size[i];
    const bool may_be_zero = i == shape->may_be_zero;
    if (s > 0 || (may_be_zero && s == 0)) continue;
    if (!object) return std::string("size of a ") + shape->name + " is not positive";
    return "size[" + std::to_string(i) + "] is " + number(s, source) + " (must be " +
           (may_be_zero ? "zero or positive" : "positive") + ")";
  }

  const double* q = f.rotation;
  const double norm = quaternion_norm(q);
  if (!(std::fabs(norm - 1.0) <= kQuaternionTolerance)) {
    if (!object)
      return "rotation quaternion of norm " + number(norm, source) + " (a unit quaternion within " +
             tolerance() + ")";
    return "rotation <" + number(q[0], source) + ", " + number(q[1], source) + ", " + number(q[2], source) +
           ", " + number(q[3], source) + "> has norm " + number(norm, source) +
           " (a unit quaternion w, x, y, z within " + tolerance() + ")";
  }
  return "";
}

}  // namespace povstream::wire::object_record
