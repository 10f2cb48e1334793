#include "mesh_vtk.hpp"

#include <vtkCellArray.h>
#include <vtkFloatArray.h>
#include <vtkFlyingEdges3D.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSMPTools.h>
#include <vtkVersion.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace povstream::bench {

VtkResult vtk_flying_edges(const float* values, std::array<int, 3> dims, double iso, bool normals,
                           int threads) {
  vtkSMPTools::Initialize(threads);
  vtkNew<vtkFloatArray> scalars;
  const vtkIdType n = vtkIdType(dims[0]) * dims[1] * dims[2];
  scalars->SetArray(const_cast<float*>(values), n, 1);  // 1: VTK must not free it
  scalars->SetName("v");
  vtkNew<vtkImageData> image;
  image->SetDimensions(dims[0], dims[1], dims[2]);
  image->SetOrigin(0.5, 0.5, 0.5);
  image->SetSpacing(1, 1, 1);
  image->GetPointData()->SetScalars(scalars);
  vtkNew<vtkFlyingEdges3D> fe;
  fe->SetInputData(image);
  fe->SetValue(0, iso);
  fe->SetComputeNormals(normals);
  fe->SetComputeGradients(false);
  fe->SetComputeScalars(false);
  const auto t0 = std::chrono::steady_clock::now();
  fe->Update();
  const auto t1 = std::chrono::steady_clock::now();
  VtkResult r;
  r.seconds = std::chrono::duration<double>(t1 - t0).count();
  vtkPolyData* out = fe->GetOutput();
  r.vertices = std::size_t(out->GetNumberOfPoints());
  r.triangles = std::size_t(out->GetNumberOfPolys());
  vtkPoints* pts = out->GetPoints();
  vtkCellArray* polys = out->GetPolys();
  polys->InitTraversal();
  vtkIdType npts;
  const vtkIdType* ids;
  while (polys->GetNextCell(npts, ids)) {
    if (npts != 3) continue;
    double a[3], b[3], c[3];
    pts->GetPoint(ids[0], a);
    pts->GetPoint(ids[1], b);
    pts->GetPoint(ids[2], c);
    // In float, as VTK stores them and POV-Ray would.
    const double u[3] = {float(b[0]) - float(a[0]), float(b[1]) - float(a[1]), float(b[2]) - float(a[2])};
    const double w[3] = {float(c[0]) - float(a[0]), float(c[1]) - float(a[1]), float(c[2]) - float(a[2])};
    const double x = u[1] * w[2] - u[2] * w[1], y = u[2] * w[0] - u[0] * w[2], z = u[0] * w[1] - u[1] * w[0];
    if (!(x * x + y * y + z * z > 0)) ++r.zero_area;
  }
  return r;
}

VtkResult vtk_mesh2_file(const float* values, std::array<int, 3> dims, double iso, int threads,
                         const char* path) {
  const auto t0 = std::chrono::steady_clock::now();
  vtkSMPTools::Initialize(threads);
  vtkNew<vtkFloatArray> scalars;
  const vtkIdType n = vtkIdType(dims[0]) * dims[1] * dims[2];
  scalars->SetArray(const_cast<float*>(values), n, 1);
  scalars->SetName("v");
  vtkNew<vtkImageData> image;
  image->SetDimensions(dims[0], dims[1], dims[2]);
  image->SetOrigin(0.5, 0.5, 0.5);  // sample i centred at i + 0.5, as povstream mesh's cell frame
  image->SetSpacing(1, 1, 1);
  image->GetPointData()->SetScalars(scalars);
  vtkNew<vtkFlyingEdges3D> fe;
  fe->SetInputData(image);
  fe->SetValue(0, iso);
  fe->SetComputeNormals(true);
  fe->SetComputeGradients(false);
  fe->SetComputeScalars(false);
  fe->Update();
  vtkPolyData* out = fe->GetOutput();
  VtkResult r;
  r.vertices = std::size_t(out->GetNumberOfPoints());
  r.triangles = std::size_t(out->GetNumberOfPolys());
  FILE* f = std::fopen(path, "w");
  if (!f) throw std::runtime_error(std::string(path) + ": cannot open for writing");
  vtkPoints* pts = out->GetPoints();
  vtkDataArray* normals = out->GetPointData()->GetNormals();
  std::fprintf(f, "mesh2 {\nvertex_vectors {\n%zu", r.vertices);
  for (vtkIdType i = 0; i < vtkIdType(r.vertices); ++i) {
    double p[3];
    pts->GetPoint(i, p);
    std::fprintf(f, ",\n<%g,%g,%g>", p[0], p[2], p[1]);
  }
  std::fprintf(f, "\n}\n");
  if (normals) {
    std::fprintf(f, "normal_vectors {\n%zu", r.vertices);
    for (vtkIdType i = 0; i < vtkIdType(r.vertices); ++i) {
      double v[3];
      normals->GetTuple(i, v);
      std::fprintf(f, ",\n<%g,%g,%g>", v[0], v[2], v[1]);
    }
    std::fprintf(f, "\n}\n");
  }
  std::fprintf(f, "face_indices {\n%zu", r.triangles);
  vtkCellArray* polys = out->GetPolys();
  polys->InitTraversal();
  vtkIdType npts;
  const vtkIdType* ids;
  while (polys->GetNextCell(npts, ids))
    if (npts == 3) std::fprintf(f, ",\n<%lld,%lld,%lld>", (long long)ids[0], (long long)ids[1], (long long)ids[2]);
  std::fprintf(f, "\n}\ninside_vector <0.3119, 0.5417, 0.7806>\n}\n");
  if (std::ferror(f) | std::fclose(f)) throw std::runtime_error(std::string(path) + ": write failed");
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

const char* vtk_version() {
  return vtkVersion::GetVTKVersion();
}

}  // namespace povstream::bench
