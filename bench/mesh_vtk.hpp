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

}  // namespace povstream::bench
