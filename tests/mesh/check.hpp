#pragma once
// What a mesh must be, counted: welded, closed, manifold, consistently oriented, no degenerate or
// duplicate triangles, finite; its area and signed volume.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "povstream/mesh/marching_cubes.hpp"

namespace povstream::mesh::test {

struct Topology {
  std::size_t boundary_edges = 0;      // used by one triangle
  std::size_t non_manifold_edges = 0;  // used by more than two
  std::size_t misoriented_edges = 0;   // two triangles running the edge the same way
  std::size_t zero_area = 0;       // area 0 once the vertices are rounded to float (as POV-Ray stores them)
  std::size_t repeated_index = 0;  // a triangle naming one vertex twice
  std::size_t duplicate_triangles = 0;
  std::size_t coincident_vertices = 0;  // two vertices at the same float position
  std::size_t non_finite = 0;           // vertex or normal components
  std::size_t unused_vertices = 0;
  std::size_t bad_index = 0;
  double area = 0, volume = 0;  // signed volume: > 0 for outward orientation
  long euler = 0;               // V - E + F
  bool closed() const {
    return boundary_edges == 0 && non_manifold_edges == 0 && misoriented_edges == 0 && zero_area == 0 &&
           repeated_index == 0 && duplicate_triangles == 0 && coincident_vertices == 0 && non_finite == 0 &&
           unused_vertices == 0 && bad_index == 0;
  }
  std::string str() const;
};

Topology check(const Mesh& m);

// Volume views over a vector.
template <class T>
VolumeView<T> view(const std::vector<T>& v, std::array<int, 3> dims, std::array<int, 3> first = {1, 1, 1}) {
  VolumeView<T> w;
  w.values = v.data();
  w.dims = dims;
  w.first_cell = first;
  return w;
}

}  // namespace povstream::mesh::test
