#pragma once
// The 256 marching-cubes cases, built at first use from one rule instead of typed in: on every cube face
// the inside corners are cut off one run at a time (on an ambiguous face, with two diagonal inside
// corners, each is cut off on its own: the gas stays connected). The rule looks at the face's four
// corners only, so two cubes sharing a face cut it the same way and the mesh is watertight. The cuts of
// the six faces link into closed loops; each loop is triangulated without a chord between two vertices of
// one face (a chord there could also be made by the neighbouring cube: a non-manifold edge).
#include <array>
#include <cstdint>

namespace povstream::mesh::detail {

// Corner c of a cube sits at (c & 1, c >> 1 & 1, c >> 2 & 1). Edges 0-3 run along x at (y, z) = (0,0),
// (1,0), (0,1), (1,1); 4-7 along y at (x, z) = (0,0), (1,0), (0,1), (1,1); 8-11 along z at (x, y) = (0,0),
// (1,0), (0,1), (1,1).
inline constexpr int kEdgeCorners[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3},
                                            {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};

inline constexpr int kMaxCaseTriangles = 12;

struct CubeCase {
  std::uint8_t triangles = 0;                    // how many
  std::uint16_t edges = 0;                       // bit e: edge e is crossed
  std::uint8_t edge[kMaxCaseTriangles][3] = {};  // counter-clockwise seen from outside
};

// Indexed by the inside corners: bit c set when corner c is inside.
const std::array<CubeCase, 256>& cube_cases();

}  // namespace povstream::mesh::detail
