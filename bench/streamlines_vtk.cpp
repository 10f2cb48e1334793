#include "streamlines_vtk.hpp"

#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDataArray.h>
#include <vtkDoubleArray.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSMPTools.h>
#include <vtkStreamTracer.h>

#include <cmath>
#include <stdexcept>

#include "povstream/scene/streamlines.hpp"

namespace povstream::bench {

struct VtkStreamTracer::Impl {
  vtkNew<vtkDoubleArray> vectors;
  vtkNew<vtkImageData> image;
  vtkNew<vtkPoints> seed_points;
  vtkNew<vtkPolyData> seeds;
  vtkNew<vtkStreamTracer> tracer;
  std::size_t seed_count = 0;
};

VtkStreamTracer::VtkStreamTracer(const scene::VectorGrid& grid, const std::vector<std::array<double, 3>>& seeds,
                                 double step, double max_length)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  const vtkIdType samples = vtkIdType(grid.n[0]) * grid.n[1] * grid.n[2];
  if (grid.values.size() != std::size_t(3 * samples))
    throw std::invalid_argument("VtkStreamTracer: the grid must hold 3 values per sample");
  m.vectors->SetNumberOfComponents(3);
  m.vectors->SetArray(const_cast<double*>(grid.values.data()), 3 * samples, 1);  // 1: VTK must not free it
  m.vectors->SetName("u");
  m.image->SetDimensions(grid.n[0], grid.n[1], grid.n[2]);  // x fastest, as VectorGrid's samples
  m.image->SetOrigin(grid.origin[0], grid.origin[1], grid.origin[2]);
  m.image->SetSpacing(grid.spacing, grid.spacing, grid.spacing);
  m.image->GetPointData()->SetVectors(m.vectors);

  m.seed_points->SetDataTypeToDouble();
  for (const auto& s : seeds) m.seed_points->InsertNextPoint(s[0], s[1], s[2]);
  m.seeds->SetPoints(m.seed_points);
  m.seed_count = seeds.size();

  vtkStreamTracer* t = m.tracer;
  t->SetInputData(m.image);
  t->SetSourceData(m.seeds);
  t->SetIntegratorTypeToRungeKutta4();
  t->SetIntegrationStepUnit(vtkStreamTracer::LENGTH_UNIT);
  t->SetInitialIntegrationStep(step);
  t->SetMinimumIntegrationStep(step);
  t->SetMaximumIntegrationStep(step);
  t->SetMaximumPropagation(max_length);
  // Never the bound: povstream's own allowance, ceil(length / step) + 64 steps.
  t->SetMaximumNumberOfSteps(vtkIdType(std::ceil(max_length / step)) + 64);
  t->SetTerminalSpeed(0);  // stops only where the speed is 0, as povstream's stop_speed 0
  t->SetIntegrationDirectionToBoth();
  t->SetComputeVorticity(false);  // on by default; povstream computes nothing of the kind
}

VtkStreamTracer::~VtkStreamTracer() = default;

void VtkStreamTracer::run() {
  impl_->tracer->Modified();
  impl_->tracer->Update();
}

std::vector<std::vector<std::array<double, 3>>> VtkStreamTracer::lines() const {
  vtkPolyData* out = impl_->tracer->GetOutput();
  vtkDataArray* seed_ids = out->GetCellData()->GetArray("SeedIds");
  if (!seed_ids) throw std::runtime_error("vtkStreamTracer: no SeedIds in its output");
  std::vector<std::vector<std::array<double, 3>>> lines(impl_->seed_count);
  vtkCellArray* cells = out->GetLines();
  cells->InitTraversal();
  vtkIdType npts;
  const vtkIdType* ids;
  for (vtkIdType cell = 0; cells->GetNextCell(npts, ids); ++cell) {
    const auto seed = static_cast<std::size_t>(seed_ids->GetTuple1(cell));
    if (seed >= lines.size()) throw std::runtime_error("vtkStreamTracer: a SeedId beyond the seeds");
    auto& line = lines[seed];
    const auto point = [&](vtkIdType i) {
      double p[3];
      out->GetPoint(ids[i], p);
      return std::array<double, 3>{p[0], p[1], p[2]};
    };
    // The first direction's cell goes in reversed (it ends at the seed), the second's after it without
    // its first point, the seed again.
    if (line.empty())
      for (vtkIdType i = npts - 1; i >= 0; --i) line.push_back(point(i));
    else
      for (vtkIdType i = 1; i < npts; ++i) line.push_back(point(i));
  }
  return lines;
}

void vtk_threads(int threads) {
  vtkSMPTools::Initialize(threads);
}

}  // namespace povstream::bench
