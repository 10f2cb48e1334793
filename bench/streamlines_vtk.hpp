#pragma once
// VTK's vtkStreamTracer on a VectorGrid's samples (bench_streamlines' reference; built only with VTK).
#include <array>
#include <cstddef>
#include <memory>
#include <vector>

namespace povstream::scene {
struct VectorGrid;
}

namespace povstream::bench {

// A vtkStreamTracer set up once on the grid's samples (wrapped, not copied: the grid must outlive it) and
// the seeds: RK4, a fixed step in length units (initial = min = max), both directions, max_length per
// direction, terminal speed 0, vorticity off. run() integrates every line again (Update() after Modified(),
// on the threads vtkSMPTools was initialised with); lines() reads the last run's output.
class VtkStreamTracer {
 public:
  VtkStreamTracer(const scene::VectorGrid& grid, const std::vector<std::array<double, 3>>& seeds, double step,
                  double max_length);
  ~VtkStreamTracer();
  VtkStreamTracer(const VtkStreamTracer&) = delete;
  VtkStreamTracer& operator=(const VtkStreamTracer&) = delete;

  void run();
  // One line per seed, in seed order: its backward points, then the seed, then its forward points. VTK
  // writes each direction as a cell of its own that starts at the seed: the seed is kept once.
  std::vector<std::vector<std::array<double, 3>>> lines() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// vtkSMPTools::Initialize(threads): the threads VTK's filters use from then on.
void vtk_threads(int threads);

}  // namespace povstream::bench
