#pragma once
// The record of one rigid object on the wire (PAYLOAD_KIND_OBJECTS, povstream.proto): 22 slots of 8 bytes,
// slot kId the id's 64 bits (a little-endian uint64), the others float64 values. The adaptor writes them,
// the server's Objects stage reads them; both name the fields through these offsets and move the id
// through put_id/get_id.
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace povstream::wire::object_record {

inline constexpr std::size_t kId = 0;                // the id's bits, not a number (put_id, get_id)
inline constexpr std::size_t kShape = 1;             // 1 sphere, 2 box, 3 capsule, 4 cylinder, 5 plane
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

}  // namespace povstream::wire::object_record
