#pragma once
// The record of one rigid object on the wire (PAYLOAD_KIND_OBJECTS, povstream.proto): 22 slots of 8 bytes,
// slot kId the id's 64 bits (a little-endian uint64), the others float64 values. The adaptor writes them,
// the server's Objects stage reads them; both name the fields through these offsets and move the id
// through put_id/get_id.
//
// Beside the layout, the rules a valid object obeys, written once: the adaptor checks every object with
// them before it travels, the server every record it reads (a record may come from another client), so
// both sides refuse the same objects. ok() is the path every valid object takes (no message built); why()
// says which rule a bad one breaks.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

namespace povstream::wire::object_record {

inline constexpr std::size_t kId = 0;                // the id's bits, not a number (put_id, get_id)
inline constexpr std::size_t kShape = 1;             // a ShapeRule's number (kShapeRules)
inline constexpr std::size_t kVisType = 2;           // PovVisType id, 0 = none
inline constexpr std::size_t kSize = 3;              // 3 values
inline constexpr std::size_t kPosition = 6;          // 3 values
inline constexpr std::size_t kRotation = 9;          // 4 values: w, x, y, z
inline constexpr std::size_t kVelocity = 13;         // 3 values
inline constexpr std::size_t kAngularVelocity = 16;  // 3 values
inline constexpr std::size_t kForce = 19;            // 3 values
inline constexpr std::size_t kDoubles = 22;          // the payload's components

inline constexpr int kShapeSphere = 1, kShapeBox = 2, kShapeCapsule = 3, kShapeCylinder = 4, kShapePlane = 5;

// The id travels as its 64 bits in the slot of a double, so every uint64 arrives exactly; whatever double
// those bits would spell (a NaN, an infinity) does not matter: the slot is never read as a number.
inline void put_id(double* record, std::uint64_t id) {
  static_assert(sizeof(double) == sizeof(std::uint64_t));
  std::memcpy(record + kId, &id, sizeof id);
}
inline std::uint64_t get_id(const double* record) {
  std::uint64_t id;
  std::memcpy(&id, record + kId, sizeof id);
  return id;
}

// "position[1]", "vis type": the name of a record's slot in messages.
std::string slot_name(std::size_t slot);

// --- The rules -------------------------------------------------------------------------------------------

// |q| may differ from 1 by this much (a solver's rounding over many steps); the quaternion travels and is
// drawn normalized.
inline constexpr double kQuaternionTolerance = 1e-3;

// A vis type is a PovVisType id: an integer from 0 (none) below this.
inline constexpr double kVisTypeEnd = 2147483648.0;

// What each shape reads of the three sizes (povstream_shape in adaptor.h says what they mean). A used size
// is positive, except the one that may be 0; an unused one is not read (the adaptor sends it as 0; in a
// record it must still be finite, as every value).
struct ShapeRule {
  int number;        // the kShape slot's value
  const char* name;  // "sphere": in messages and the scene's comments
  int sizes;         // size[0 .. sizes) are used
  int may_be_zero;   // the used size that may be 0, or -1
};
inline constexpr ShapeRule kShapeRules[] = {
    {kShapeSphere, "sphere", 1, -1},      // radius
    {kShapeBox, "box", 3, -1},            // edge lengths
    {kShapeCapsule, "capsule", 2, 1},     // radius, cylindrical part (none: a sphere)
    {kShapeCylinder, "cylinder", 2, -1},  // radius, length
    {kShapePlane, "plane", 0, -1}};
inline constexpr int kShapeCount = int(sizeof kShapeRules / sizeof kShapeRules[0]);
static_assert(kShapeRules[0].number == 1 && kShapeRules[kShapeCount - 1].number == kShapeCount,
              "kShapeRules is indexed by the shape's number - 1");

// The rule of shape number v (a record's slot or an object's int); nullptr if v names no shape.
inline const ShapeRule* shape_rule(double v) {
  if (!(v >= 1 && v <= kShapeCount)) return nullptr;
  const int n = static_cast<int>(v);
  return n == v ? &kShapeRules[n - 1] : nullptr;
}

inline bool vis_type_ok(double v) {
  return v >= 0 && v < kVisTypeEnd && static_cast<double>(static_cast<std::int64_t>(v)) == v;
}

inline double quaternion_norm(const double* q) {
  return std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
}

// An object's values where they are: a record's slots (of_record) or the C API's povstream_object. The id
// is not among them: any 64 bits are an id, and its slot is never read as a number.
struct Fields {
  double shape, vis_type;
  const double *size, *position, *rotation, *velocity, *angular_velocity, *force;
};
inline Fields of_record(const double* r) {
  return {r[kShape],     r[kVisType],          r + kSize, r + kPosition, r + kRotation,
          r + kVelocity, r + kAngularVelocity, r + kForce};
}

// Who checks. The adaptor checks an Object a solver filled in: the sizes its shape does not use are not
// read (they travel as 0), and messages name the C API's fields. The server checks a Record off the wire:
// every slot but the id is a value the scene may read, so each must be finite, and messages name the
// record's fields.
enum class Source { Object, Record };

// True if the fields obey every rule; then *norm is |q|, which normalizes the quaternion. Builds no
// message and branches little: the path of every valid object (the adaptor's per-object cost).
inline bool ok(const Fields& f, Source source, double* norm) {
  const ShapeRule* shape = shape_rule(f.shape);
  if (!shape || !vis_type_ok(f.vis_type)) return false;
  // x * 0 is 0 for finite x and NaN for NaN and the infinities: one comparison for every value.
  double zero = 0;
  for (int i = 0; i < 3; ++i)
    zero += f.position[i] * 0 + f.velocity[i] * 0 + f.angular_velocity[i] * 0 + f.force[i] * 0;
  for (int i = 0; i < 4; ++i) zero += f.rotation[i] * 0;
  const int finite_sizes = source == Source::Record ? 3 : shape->sizes;
  for (int i = 0; i < finite_sizes; ++i) zero += f.size[i] * 0;
  if (zero != 0) return false;
  for (int i = 0; i < shape->sizes; ++i)
    if (!(f.size[i] > 0 || (i == shape->may_be_zero && f.size[i] == 0))) return false;
  *norm = quaternion_norm(f.rotation);
  return std::fabs(*norm - 1.0) <= kQuaternionTolerance;
}

// "" if ok() holds, else the first rule broken, in this order: the shape, the vis type, every value
// finite (in the record's order), the sizes, the quaternion's norm. Each Source keeps its own wording
// ("position[1] is nan", "size[0] is 0 (must be positive)", "rotation quaternion of norm 2 ...").
std::string why(const Fields& f, Source source);

}  // namespace povstream::wire::object_record
