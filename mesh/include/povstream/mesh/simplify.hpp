#pragma once
// Quadric edge collapse (Garland-Heckbert) of a closed mesh within a bound on the distance to the mesh it
// started from. POV-Ray's parse of a mesh2 costs per triangle: fewer triangles where the surface is flat
// make the frame cheaper at an error the caller chooses.
//
// The result stays closed, welded, manifold and outward-oriented. A collapse is rejected when it would
// break the link condition (a non-manifold edge or a pinched vertex), shrink a component below a
// tetrahedron, flip or degenerate a triangle, or take the surface farther than max_distance from the input
// in either direction, or (with normals) make an edge whose ends' normals differ by more than
// max_normal_angle. The distance is checked for every point, not for samples:
//   - every input vertex stays assigned to one output triangle within max_distance of it (checked against
//     the new triangles whenever its triangle changes: the distance to a subset of the surface bounds the
//     distance to all of it);
//   - every point of every new triangle is within max_distance of the input's triangles: the triangle is
//     split in four until each piece passes, either because one input triangle is within max_distance of
//     the piece's three corners (the distance to a triangle is convex, so then of all its points), or
//     because the distance at its centroid plus its radius (the farthest corner) is (distance is
//     1-Lipschitz).
#include <cstdint>

#include "povstream/mesh/marching_cubes.hpp"

namespace povstream::mesh {

struct SimplifyOptions {
  double max_distance = 0;  // cell units; 0: the mesh is returned unchanged
  // With normals: the most the merged vertex's normal may differ from any neighbour's, in degrees. POV-Ray
  // interpolates normals across a triangle; beyond this, creases and tight bends shade visibly smeared.
  double max_normal_angle = 20;
  // Pieces of one new triangle the check may split before it gives up (and rejects the collapse): bounds
  // the work of one collapse; the collapses run from a priority queue of vertices (O(n log n)).
  int max_checks_per_triangle = 4096;
};

struct SimplifyStats {
  std::size_t triangles_in = 0, triangles_out = 0;
  std::size_t collapses = 0;
  std::size_t rejected_topology = 0;  // link condition, tetrahedron, flipped or degenerate triangle
  std::size_t rejected_distance = 0;  // an input vertex or a point of a new triangle beyond the bound
  std::size_t rejected_normal = 0;    // normals across a new edge beyond max_normal_angle
};

// The mesh simplified within options.max_distance. Normals (when the mesh has them) follow the vertices: a
// merged vertex gets its endpoints' normals blended by where it lands on the edge. Throws
// std::invalid_argument naming the cause when max_distance is negative or not finite, or when the mesh is
// not closed and manifold (an edge not in exactly two triangles, a bad index).
Mesh simplify(const Mesh& mesh, const SimplifyOptions& options, SimplifyStats* stats = nullptr);

}  // namespace povstream::mesh
