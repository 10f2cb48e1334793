#include "objects.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "extract.hpp"
#include "log.hpp"
#include "povstream/wire/object_record.hpp"

namespace povstream::adaptor {
namespace {

namespace rec = wire::object_record;

static_assert(rec::kShapeSphere == POVSTREAM_SPHERE && rec::kShapeBox == POVSTREAM_BOX &&
                  rec::kShapeCapsule == POVSTREAM_CAPSULE && rec::kShapeCylinder == POVSTREAM_CYLINDER &&
                  rec::kShapePlane == POVSTREAM_PLANE,
              "the wire's shape numbers are the C API's");

// "position[1] is nan" or "".
std::string not_finite(const char* what, const double* v, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i]))
      return std::string(what) + "[" + std::to_string(i) + "] is " +
             (std::isnan(v[i]) ? "nan"
              : v[i] > 0       ? "inf"
                               : "-inf");
  return "";
}

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

constexpr std::size_t kMaxLines = 8;  // objects named in one call's error; the rest are counted

int used_sizes(int shape) {
  return shape == POVSTREAM_BOX ? 3 : shape == POVSTREAM_SPHERE ? 1 : shape == POVSTREAM_PLANE ? 0 : 2;
}

// check_object's checks without their messages (the path every valid object takes, with no string
// built); on success *norm is |q|. x * 0 is 0 for finite x and NaN for NaN and infinities.
bool object_ok(const povstream_object& o, double* norm) {
  if (o.shape < POVSTREAM_SPHERE || o.shape > POVSTREAM_PLANE || o.vis_type < 0) return false;
  double zero = 0;
  for (int i = 0; i < 3; ++i)
    zero += o.position[i] * 0 + o.velocity[i] * 0 + o.angular_velocity[i] * 0 + o.force[i] * 0;
  for (int i = 0; i < 4; ++i) zero += o.rotation[i] * 0;
  if (zero != 0) return false;
  const int used = used_sizes(o.shape);
  for (int i = 0; i < used; ++i)
    if (!(o.size[i] > 0 || (o.shape == POVSTREAM_CAPSULE && i == 1 && o.size[i] == 0)) ||
        !std::isfinite(o.size[i]))
      return false;
  const double* q = o.rotation;
  *norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  return std::fabs(*norm - 1.0) <= kQuaternionTolerance;
}

// The record of a valid object (layout in povstream.proto).
void write_record(const povstream_object& o, double norm, double* r) {
  const int used = used_sizes(o.shape);
  rec::put_id(r, o.id);  // any uint64: its bits travel
  r[rec::kShape] = o.shape;
  r[rec::kVisType] = o.vis_type;
  for (int i = 0; i < 3; ++i) {
    r[rec::kSize + i] = i < used ? o.size[i] : 0.0;
    r[rec::kPosition + i] = o.position[i];
    r[rec::kVelocity + i] = o.velocity[i];
    r[rec::kAngularVelocity + i] = o.angular_velocity[i];
    r[rec::kForce + i] = o.force[i];
  }
  for (int i = 0; i < 4; ++i) r[rec::kRotation + i] = o.rotation[i] / norm;
}

}  // namespace

std::string check_object(const povstream_object& o, double* r) {
  if (o.shape < POVSTREAM_SPHERE || o.shape > POVSTREAM_PLANE)
    return "unknown shape " + std::to_string(o.shape) + " (1 sphere, 2 box, 3 capsule, 4 cylinder, 5 plane)";
  if (o.vis_type < 0) return "vis_type " + std::to_string(o.vis_type) + " is negative (0 = none)";
  std::string why;
  if (!(why = not_finite("position", o.position, 3)).empty() ||
      !(why = not_finite("rotation", o.rotation, 4)).empty() ||
      !(why = not_finite("velocity", o.velocity, 3)).empty() ||
      !(why = not_finite("angular_velocity", o.angular_velocity, 3)).empty() ||
      !(why = not_finite("force", o.force, 3)).empty())
    return why;
  // The size entries each shape uses; the others are ignored (and travel as 0).
  double size[3] = {0, 0, 0};
  const int used = o.shape == POVSTREAM_BOX      ? 3
                   : o.shape == POVSTREAM_SPHERE ? 1
                   : o.shape == POVSTREAM_PLANE  ? 0
                                                 : 2;
  if (!(why = not_finite("size", o.size, used)).empty()) return why;
  for (int i = 0; i < used; ++i) {
    size[i] = o.size[i];
    // A capsule's cylindrical part may be empty (a sphere); every other used size is positive.
    const bool may_be_zero = o.shape == POVSTREAM_CAPSULE && i == 1;
    if (size[i] < 0 || (size[i] == 0 && !may_be_zero))
      return "size[" + std::to_string(i) + "] is " + number(size[i]) + " (must be " +
             (may_be_zero ? "zero or positive" : "positive") + ")";
  }
  const double* q = o.rotation;
  const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (!(std::fabs(norm - 1.0) <= kQuaternionTolerance))
    return "rotation <" + number(q[0]) + ", " + number(q[1]) + ", " + number(q[2]) + ", " + number(q[3]) +
           "> has norm " + number(norm) + " (a unit quaternion w, x, y, z within 1e-3)";

  write_record(o, norm, r);
  return "";
}

std::size_t ObjectProducer::put(const povstream_object* objects, std::size_t count, Frames& frames) {
  if (counted_frame_ != frames.number()) {
    counted_frame_ = frames.number();
    calls_ = 0;
  }
  const std::uint32_t patch = calls_++;
  error_.clear();
  valid_.clear();
  std::size_t bad = 0;
  double scratch[rec::kDoubles];
  for (std::size_t i = 0; i < count; ++i) {
    double norm;
    if (object_ok(objects[i], &norm)) {
      valid_.push_back(i);
      continue;
    }
    const std::string why = check_object(objects[i], scratch);
    if (why.empty()) {  // the two checks agree (tests); should they not, the object is not lost
      valid_.push_back(i);
      continue;
    }
    if (++bad <= kMaxLines)
      error_ += std::string(error_.empty() ? "" : "\n") + tag(rank_) + " put_objects: object " +
                std::to_string(i) + " (id " + std::to_string(objects[i].id) + ") rejected: " + why;
  }
  if (bad > kMaxLines) error_ += "\n... and " + std::to_string(bad - kMaxLines) + " more objects rejected";
  if (bad) {
    const std::uint64_t before = rejected_;
    rejected_ += bad;
    // The first rejection and then every power of two: visible in the solver's log without flooding it.
    for (std::uint64_t p = 1; p <= rejected_; p <<= 1)
      if (p > before) {
        log_warning(rank_, "frame " + std::to_string(frames.number()) + ": " + std::to_string(bad) +
                               " object(s) rejected (" + std::to_string(rejected_) +
                               " so far); first: " + error_.substr(0, error_.find('\n')));
        break;
      }
  }
  if (valid_.empty() || frames.dropped()) return bad;
  const std::size_t bytes = valid_.size() * rec::kDoubles * sizeof(double);
  Bulk values = frames.reserve(bytes);
  if (!values.data()) return bad;
  // Records are written into a chunk that stays in L1 and streamed into the send buffer from there
  // (extract.hpp says why): written in place, a frame of many objects is several times slower whenever
  // the network thread's CPU still holds the buffer's lines (bench_objects).
  constexpr std::size_t kChunk = 16;  // records
  alignas(64) double chunk[kChunk * rec::kDoubles];
  auto* out = values.data();
  for (std::size_t first = 0; first < valid_.size(); first += kChunk) {
    const std::size_t n = std::min(kChunk, valid_.size() - first);
    for (std::size_t j = 0; j < n; ++j) {
      const povstream_object& o = objects[valid_[first + j]];
      const double* q = o.rotation;
      write_record(o, std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]),
                   chunk + j * rec::kDoubles);
    }
    const std::size_t chunk_bytes = n * rec::kDoubles * sizeof(double);
    stream_to_send_buffer(out, chunk, chunk_bytes);
    out += chunk_bytes;
  }
  stream_fence();
  PayloadSpec spec;
  spec.kind = wire::PAYLOAD_KIND_OBJECTS;
  spec.item = 0;
  spec.patch = patch;
  spec.type = wire::VALUE_TYPE_FLOAT64;
  spec.components = rec::kDoubles;
  spec.records = valid_.size();
  frames.send(spec, std::move(values));
  return bad;
}

}  // namespace povstream::adaptor
