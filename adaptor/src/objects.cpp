#include "objects.hpp"

#include <algorithm>
#include <string>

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

constexpr std::size_t kMaxLines = 8;  // objects named in one call's error; the rest are counted

// The object's fields as the record's rules read them (object_record.hpp).
rec::Fields fields(const povstream_object& o) {
  return {double(o.shape), double(o.vis_type), o.size, o.position, o.rotation,
          o.velocity,      o.angular_velocity, o.force};
}

// The record of a valid object (layout in povstream.proto).
void write_record(const povstream_object& o, double norm, double* r) {
  const rec::ShapeRule* shape = rec::shape_rule(o.shape);
  const int used = shape ? shape->sizes : 0;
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

std::size_t ObjectProducer::put(const povstream_object* objects, std::size_t count, Frames& frames) {
  if (counted_frame_ != frames.number()) {
    counted_frame_ = frames.number();
    calls_ = 0;
  }
  const std::uint32_t patch = calls_++;
  error_.clear();
  valid_.clear();
  std::size_t bad = 0;
  for (std::size_t i = 0; i < count; ++i) {
    const rec::Fields f = fields(objects[i]);
    double norm;
    if (rec::ok(f, rec::Source::Object, &norm)) {
      valid_.push_back(i);
      continue;
    }
    const std::string why = rec::why(f, rec::Source::Object);  // built for bad objects only
    if (why.empty()) {  // ok() and why() agree (tests); should they not, the object is not lost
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
      write_record(o, rec::quaternion_norm(o.rotation), chunk + j * rec::kDoubles);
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
