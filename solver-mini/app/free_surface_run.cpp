#include "free_surface_run.hpp"

#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <memory>
#include <string>

#include "field_sink.hpp"
#include "povstream/lbm/free_surface.hpp"
#include "run_common.hpp"

namespace lbm_mini {
namespace {

using povstream::lbm::Comm;
using povstream::lbm::FreeSurfaceSolver;

void announce(const FreeSurfaceRun& run, const RunSettings& settings, const Comm& comm,
              const povstream::lbm::FreeSurfaceDiagnostics& d0, const Printer& out) {
  const auto& p = *settings.free_surface;
  char line[512];
  std::snprintf(line, sizeof line,
                "lbm-mini: %s, free surface, domain %dx%dx%d on %d rank(s) as %dx%dx%d blocks, %s tau %.6g, "
                "gravity <%g,%g,%g>, %lld liquid cells, %lld steps",
                run.parameter_file.c_str(), p.domain[0], p.domain[1], p.domain[2], comm.size(),
                comm.dims()[0], comm.dims()[1], comm.dims()[2],
                p.collision == povstream::lbm::Collision::TRT ? "TRT" : "BGK", p.tau, p.gravity[0],
                p.gravity[1], p.gravity[2], (long long)(d0.liquid_cells + d0.interface_cells),
                (long long)settings.timesteps);
  out.say(line);
}

}  // namespace

int run_free_surface(const FreeSurfaceRun& run, const RunSettings& settings) {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  const Printer out(rank);
  const auto& p = *settings.free_surface;

  std::unique_ptr<Comm> comm;
  std::unique_ptr<FreeSurfaceSolver> solver;
  try {
    comm = std::make_unique<Comm>(MPI_COMM_WORLD, p.domain, p.periodic);
    solver = std::make_unique<FreeSurfaceSolver>(p, *comm);
  } catch (const std::exception& e) {
    out.complain(e.what());
    return kExitUsage;
  }
  const auto& blk = comm->block();
  const auto d0 = solver->diagnostics();
  announce(run, settings, *comm, d0, out);

  auto opened = open_sink(run.parameter_file, run.has_povray, p.domain.data(), out);
  if (!opened) return kExitUsage;
  const std::unique_ptr<FieldSink> sink = std::move(*opened);
  const bool need_rho = sink && sink->needs_field("FIELD_DENS");
  const bool need_u = sink && sink->needs_field("FIELD_VELOCITY");
  const bool need_fill = sink && run.has_freesurface;
  if (sink)
    out.say(streaming_line({{need_fill, "fill levels"}, {need_rho, "FIELD_DENS"}, {need_u, "FIELD_VELOCITY"}},
                           "nothing (the scene has no freesurface block and no DensField)"));

  auto patch = [&](const double* data, int comps) { return block_field_patch(blk, data, comps); };
  const double cells = double(p.domain[0]) * p.domain[1] * p.domain[2];
  const double m0 = d0.mass;
  double worst_drift = 0;

  StepWork work;
  work.step = [&](std::int64_t step) {
    solver->step();
    if (sink && sink->begin_frame(step)) {
      if (need_fill) sink->put_fill_levels(patch(solver->fill_levels().data(), 1));
      if (need_rho) sink->put_field("FIELD_DENS", patch(solver->density().data(), 1));
      if (need_u) sink->put_field("FIELD_VELOCITY", patch(solver->velocity().data(), 3));
      sink->end_frame();
    }
  };
  work.unstable = [&]() -> std::optional<std::string> {
    if (auto bad = solver->check()) return bad->message();
    return std::nullopt;
  };
  work.progress = [&](std::int64_t step, Throughput& rate) {
    const auto d = solver->diagnostics();
    const double drift = (d.mass - m0) / m0;
    worst_drift = std::max(worst_drift, std::abs(drift));
    const double mlups = rate.mlups(step);
    char line[400];
    std::snprintf(line, sizeof line,
                  "step %lld/%lld  %.1f MLUPS  max|u| %.6g  rho %.6f..%.6f  liquid %lld interface %lld  "
                  "mass drift %.3g (lost %.3g)",
                  (long long)step, (long long)settings.timesteps, mlups, d.max_speed, d.min_density,
                  d.max_density, (long long)d.liquid_cells, (long long)d.interface_cells, drift,
                  d.mass_lost / m0);
    return std::string(line) + (sink ? sink_progress(*sink) : "");
  };
  const LoopEnd end = run_steps(settings, cells, out, work);
  if (end.aborted) return kExitRuntime;
  int exit_code = end.exit_code;

  if (const std::int64_t done = solver->time_step(); done > 0) {
    char line[300];
    std::snprintf(line, sizeof line,
                  "lbm-mini: %lld steps in %.3f s: %.2f MLUPS (%d ranks); largest relative mass drift %.3g",
                  (long long)done, end.seconds, cells * double(done) / end.seconds / 1e6, comm->size(),
                  worst_drift);
    out.say(line);
  }
  if (!run.dump_prefix.empty()) {
    const auto rho = solver->gather_density();
    const auto u = solver->gather_velocity();
    const auto fill = solver->gather_fill_levels();
    if (!dump_fields(run.dump_prefix, {{".rho", &rho}, {".u", &u}, {".fill", &fill}}, out) &&
        exit_code == kExitOk)
      exit_code = kExitRuntime;
  }
  if (sink) sink->close();
  return exit_code;
}

}  // namespace lbm_mini
