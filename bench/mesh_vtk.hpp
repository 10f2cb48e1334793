#pragma once
// VTK's vtkFlyingEdges3D on the same float32 volume (bench_mesh's reference; built only with VTK).
#include <array>
#include <cstddef>

namespace povstream::bench {

struct VtkResult {
  double seconds = 0;  // Update() only: the image wraps the values without copying
  std::size_t vertices = 0, triangles = 0, zero_area = 0;
};

// threads: vtkSMPTools::Initialize(threads); normals: ComputeNormals on.
VtkResult vtk_flying_edges(const float* values, std::array<int, 3> dims, double iso, bool normals,
                           int threads);
const char* vtk_version();

// The whole process a VTK user runs: vtkFlyingEdges3D (normals on, `threads` threads) on the volume, then
// the mesh written as a POV-Ray mesh2 with plain fprintf("%g") (vertices and normals <x, z, y>, one per
// line, no indentation). Returns the counts; seconds is the whole of it. Throws std::runtime_error when
// the file cannot be written.
VtkResult vtk_mesh2_file(const float* values, std::array<int, 3> dims, double iso, int threads,
                         const char* path);

}  // namespace povstream::bench
