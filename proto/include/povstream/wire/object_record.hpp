#pragma once
// The record of one rigid object on the wire (PAYLOAD_KIND_OBJECTS, povstream.proto): 22 float64 values.
// The adaptor writes them, the server's Objects stage reads them; both name the fields through these offsets.
#include <cstddef>

namespace povstream::wire::object_record {

inline constexpr std::size_t kId = 0;                // an integer < 2^53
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
inline constexpr double kMaxId = 9007199254740992.0;  // 2^53: ids below it are exact as doubles

}  // namespace povstream::wire::object_record
