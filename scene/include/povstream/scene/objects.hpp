#pragma once
// Rigid objects (report Sec. 4, Listing 3): the frame's include dat/Objects_<frame>.inc, which declares
// object<id>_position and object<id>_rotation for every object known so far and draws each present object
// with its vis type, its track (`track`) and its force (`force`). Pure functions of the configuration and
// of the frame's objects with their history (which the server's Objects stage keeps, in frame order).
//
// Frames. The solver's frame (x, y, z) is right-handed; POV-Ray's scene is the solver's with y and z
// swapped: p_pov = P p, P = [[1,0,0],[0,0,1],[0,1,0]]. P is a reflection (det -1), so an object's rotation R
// (body -> solver) becomes P R P in POV-Ray's frame, applied to the body drawn in POV-Ray's axes (P b): a
// point b of the body lies at P (R b + t) = (P R P)(P b) + P t. P R P is a proper rotation; it is not the
// rotation of the quaternion with its y and z reordered (that one turns the other way round).
//
// object<id>_rotation = <ax, ay, az>: POV-Ray `rotate` angles in degrees, applied about POV-Ray's x axis
// first, then y, then z (what `rotate <ax, ay, az>` does), whose product is P R P. So
//   object { O rotate object7_rotation translate object7_position }
// puts any object O, modelled around the origin in POV-Ray's axes, where object 7 is.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "povstream/config/povray_config.hpp"

namespace povstream::scene {

// One object's state as the solver reported it (solver frame, lattice units; povstream_object).
struct ObjectState {
  std::uint64_t id = 0;
  int shape = 1;     // 1 sphere, 2 box, 3 capsule, 4 cylinder, 5 plane (wire/object_record.hpp)
  int vis_type = 0;  // PovVisType id, 0 = none
  config::Vec3 size, position;
  std::array<double, 4> rotation{1, 0, 0, 0};  // unit quaternion w, x, y, z: body -> solver frame
  config::Vec3 velocity, angular_velocity, force;
};
const char* shape_name(int shape);  // "sphere", ..., "unknown shape"

// 3x3 matrices for column vectors (p' = m p), m[row][column].
using Mat3 = std::array<std::array<double, 3>, 3>;
Mat3 quaternion_matrix(const std::array<double, 4>& q);  // a unit quaternion's rotation
Mat3 swap_yz_conjugate(const Mat3& m);                   // P m P
Mat3 multiply(const Mat3& a, const Mat3& b);
config::Vec3 apply_matrix(const Mat3& m, const config::Vec3& v);
// What POV-Ray's `rotate <ax, ay, az>` (degrees) does: Rz(az) Ry(ay) Rx(ax).
Mat3 pov_rotate_matrix(const config::Vec3& degrees);
// The angles of a rotation for POV-Ray's `rotate` (pov_rotate_matrix(angles) == m); ay in [-90, 90].
config::Vec3 pov_rotate_angles(const Mat3& m);
// object<id>_rotation of a quaternion: pov_rotate_angles(P R(q) P).
config::Vec3 object_rotation_angles(const std::array<double, 4>& q);

// An object of a frame as the include shows it.
struct FrameObject {
  ObjectState state;    // present: this frame's state; absent: the last state it had
  bool present = true;  // reported in this frame (absent: not drawn, its declarations stay)
  // Its positions (solver frame) in the frames it was present in, in frame order, up to this frame: the
  // track, for vis types with `track` (else unused; may be empty).
  const config::Vec3* track = nullptr;
  std::size_t track_points = 0;
  std::uint64_t track_from = 0;  // the frame of track[0]
};

struct ObjectsFrame {
  std::uint64_t frame = 0;
  std::int64_t step = 0;
  std::uint64_t history_from = 0;    // the first frame the server received: tracks cannot start earlier
  double max_force = 0;              // the largest |force| of any object in the frames up to this one
  double force_length = 1;           // the length of the cone of a force of max_force (lattice units)
  std::vector<FrameObject> objects;  // every object known so far, by id
  std::vector<std::string> notes;    // comment lines for the include's head (duplicates resolved, ...)
};

// Drawing rules (docs/SCENE.md, "Objects"):
//   force: a cone from the centre along the force, of length force_length * |F| / max_force (the run's
//     largest force so far is force_length long) and base radius a tenth of its length; nothing for a
//     zero force or one below kForceMinFraction of max_force (its cone would be degenerate).
//   track: a chain of cylinders with a sphere at every joint through the positions, radius
//     track_radius(state), in the texture of the object's vis type (or the default); consecutive positions
//     closer than kTrackMinStep count once; one position alone is a sphere.
inline constexpr double kForceMinFraction = 1e-6;
inline constexpr double kTrackMinStep = 1e-6;  // lattice units
double track_radius(const ObjectState& s);     // 0.15 x the object's size scale (sphere radius, ...)

// The frame's include, dat/Objects_<frame>.inc.
std::string objects_frame_inc(const config::PovrayConfig& cfg, const ObjectsFrame& f);
std::string objects_frame_inc_path(std::uint64_t frame);
// The objects' section of Globals.inc: includes the frame's file, selected by timestep, when it exists
// (a run without objects has none).
std::string objects_section(const config::PovrayConfig& cfg);
// pov_number's text (15 significant digits, 13 where they say it to within 1e-14) by std::to_chars and
// std::from_chars, which print and read as printf and strtod do at a fraction of their cost: an include of
// 100 000 objects holds 2 million numbers. Throws std::invalid_argument for NaN and infinities.
std::string pov_number_fast(double v);

// The texture of objects without a vis type (or with one that has no texture).
std::string default_object_texture();

}  // namespace povstream::scene
