#include "free_surface_run.hpp"

#include <mpi.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "field_sink.hpp"
#include "povstream/lbm/free_surface.hpp"

namespace lbm_mini {
namespace {

using povstream::lbm::Comm;
using povstream::lbm::FreeSurfaceSolver;

constexpr int kExitRuntime = 1, kExitUsage = 2, kExitUnstable = 3;

// Raw little-endian float64, as main.cpp's --dump-fields writes the other fields.
bool write_raw(const std::string& path, const std::vector<double>& v) {
  std::ofstream out(path, std::ios::binary);
  if (!out) return false;
  for (double d : v) {
    unsigned char b[8];
    std::uint64_t bits = 0;
    static_assert(sizeof bits == sizeof d, "float64");
    std::copy_n(reinterpret_cast<const unsigned char*>(&d), 8, reinterpret_cast<unsigned char*>(&bits));
    for (int i = 0; i < 8; ++i) b[i] = static_cast<unsigned char>(bits >> (8 * i));
    out.write(reinterpret_cast<const char*>(b), 8);
  }
  return bool(out);
}

}  // namespace

int run_free_surface(const FreeSurfaceRun& run, const RunSettings& settings) {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  auto say = [&](const std::string& s) {
    if (rank == 0) std::fprintf(stdout, "%s\n", s.c_str()), std::fflush(stdout);
  };
  auto complain = [&](const std::string& s) {
    if (rank == 0) std::fprintf(stderr, "lbm-mini: %s\n", s.c_str()), std::fflush(stderr);
  };
  const auto& p = *settings.free_surface;

  std::unique_ptr<Comm> comm;
  std::unique_ptr<FreeSurfaceSolver> solver;
  try {
    comm = std::make_unique<Comm>(MPI_COMM_WORLD, p.domain, p.periodic);
    solver = std::make_unique<FreeSurfaceSolver>(p, *comm);
  } catch (const std::exception& e) {
    complain(e.what());
    return kExitUsage;
  }
  const auto& blk = comm->block();
  const auto d0 = solver->diagnostics();
  {
    char line[512];
    std::snprintf(
        line, sizeof line,
        "lbm-mini: %s, free surface, domain %dx%dx%d on %d rank(s) as %dx%dx%d blocks, %s tau %.6g, "
        "gravity <%g,%g,%g>, %lld liquid cells, %lld steps",
        run.parameter_file.c_str(), p.domain[0], p.domain[1], p.domain[2], comm->size(), comm->dims()[0],
        comm->dims()[1], comm->dims()[2], p.collision == povstream::lbm::Collision::TRT ? "TRT" : "BGK",
        p.tau, p.gravity[0], p.gravity[1], p.gravity[2], (long long)(d0.liquid_cells + d0.interface_cells),
        (long long)settings.timesteps);
    say(line);
  }

  std::unique_ptr<FieldSink> sink;
  std::string error;
  if (run.has_povray) {
    sink = open_povstream_sink(run.parameter_file, MPI_COMM_WORLD, p.domain.data(), error);
    if (!sink) {
      complain("cannot open the povstream adaptor: " + error);
      return kExitUsage;
    }
  } else {
    say("lbm-mini: no povray block: running without visualization");
  }
  const bool need_rho = sink && sink->needs_field("FIELD_DENS");
  const bool need_u = sink && sink->needs_field("FIELD_VELOCITY");
  const bool need_fill = sink && run.has_freesurface;
  if (sink)
    say(std::string("lbm-mini: streaming") + (need_fill ? " fill levels" : "") +
        (need_rho ? " FIELD_DENS" : "") + (need_u ? " FIELD_VELOCITY" : "") +
        (need_fill || need_rho || need_u ? ""
                                         : " nothing (the scene has no freesurface block and no DensField)"));

  auto patch = [&](const double* data, int comps) { return lbm_mini::block_field_patch(blk, data, comps); };

  const double cells = double(p.domain[0]) * p.domain[1] * p.domain[2];
  const double m0 = d0.mass;
  double worst_drift = 0;
  const double t_start = MPI_Wtime();
  double t_last = t_start;
  std::int64_t step_last = 0;
  int exit_code = 0;
  try {
    for (std::int64_t step = 1; step <= settings.timesteps; ++step) {
      const double t0 = MPI_Wtime();
      solver->step();
      if (sink && sink->begin_frame(step)) {
        if (need_fill) sink->put_fill_levels(patch(solver->fill_levels().data(), 1));
        if (need_rho) sink->put_field("FIELD_DENS", patch(solver->density().data(), 1));
        if (need_u) sink->put_field("FIELD_VELOCITY", patch(solver->velocity().data(), 3));
        sink->end_frame();
      }
      const bool last = step == settings.timesteps;
      if (step % settings.check_every == 0 || last) {
        if (auto bad = solver->check()) {
          complain(bad->message() + " - stopping");
          exit_code = kExitUnstable;
          break;
        }
      }
      if (step % settings.progress_every == 0 || last) {
        const auto d = solver->diagnostics();
        const double drift = (d.mass - m0) / m0;
        worst_drift = std::max(worst_drift, std::abs(drift));
        const double now = MPI_Wtime();
        const double mlups = cells * double(step - step_last) / std::max(now - t_last, 1e-12) / 1e6;
        t_last = now;
        step_last = step;
        char line[400];
        std::snprintf(line, sizeof line,
                      "step %lld/%lld  %.1f MLUPS  max|u| %.6g  rho %.6f..%.6f  liquid %lld interface %lld  "
                      "mass drift %.3g (lost %.3g)",
                      (long long)step, (long long)settings.timesteps, mlups, d.max_speed, d.min_density,
                      d.max_density, (long long)d.liquid_cells, (long long)d.interface_cells, drift,
                      d.mass_lost / m0);
        std::string s = line;
        if (sink) {
          const auto st = sink->stats();
          std::snprintf(line, sizeof line, "  frames delivered %llu dropped %llu  adaptor %.2f ms/frame",
                        (unsigned long long)st.frames_delivered, (unsigned long long)st.frames_dropped,
                        st.frames_produced ? 1e3 * st.seconds / double(st.frames_produced) : 0.0);
          s += line;
        }
        say(s);
      }
      pace_step(t0, settings.step_time);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lbm-mini: rank %d: %s\n", rank, e.what());
    std::fflush(stderr);
    MPI_Abort(MPI_COMM_WORLD, kExitRuntime);
    return kExitRuntime;
  }
  const double t_total = MPI_Wtime() - t_start;
  const std::int64_t done = solver->time_step();
  if (done > 0) {
    char line[300];
    std::snprintf(line, sizeof line,
                  "lbm-mini: %lld steps in %.3f s: %.2f MLUPS (%d ranks); largest relative mass drift %.3g",
                  (long long)done, t_total, cells * double(done) / t_total / 1e6, comm->size(), worst_drift);
    say(line);
  }
  if (!run.dump_prefix.empty()) {
    const auto rho = solver->gather_density();
    const auto u = solver->gather_velocity();
    const auto fill = solver->gather_fill_levels();
    if (rank == 0 && (!write_raw(run.dump_prefix + ".rho", rho) || !write_raw(run.dump_prefix + ".u", u) ||
                      !write_raw(run.dump_prefix + ".fill", fill))) {
      complain("cannot write " + run.dump_prefix + ".rho/.u/.fill");
      if (exit_code == 0) exit_code = kExitRuntime;
    }
  }
  if (sink) sink->close();
  return exit_code;
}

}  // namespace lbm_mini
