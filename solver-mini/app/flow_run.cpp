#include "flow_run.hpp"

#include <mpi.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "field_sink.hpp"
#include "povstream/lbm/moving_sphere.hpp"
#include "povstream/lbm/solver.hpp"
#include "run_common.hpp"

namespace lbm_mini {
namespace {

using povstream::lbm::Collision;
using povstream::lbm::Comm;
using povstream::lbm::MovingSphere;
using povstream::lbm::Solver;

// One run: the solver and its spheres, the sink, and what the time loop carries from step to step.
class Flow {
 public:
  Flow(const FlowRun& run, const RunSettings& settings, const std::vector<SphereSpec>& specs, int rank)
      : run_(run), settings_(settings), p_(settings.params), specs_(specs), out_(rank) {}

  int run() {
    if (!build()) return kExitUsage;
    announce();
    auto opened = open_sink(run_.parameter_file, run_.has_povray, p_.domain.data(), out_);
    if (!opened) return kExitUsage;
    sink_ = std::move(*opened);
    choose_fields();
    force_sum_.assign(spheres_.size(), {0, 0, 0});

    StepWork work;
    work.step = [this](std::int64_t step) { step_and_put(step); };
    work.unstable = [this]() -> std::optional<std::string> {
      fresh_macroscopic();
      if (auto bad = solver_->check()) return bad->message();
      return std::nullopt;
    };
    work.progress = [this](std::int64_t step, Throughput& rate) { return progress(step, rate); };
    const LoopEnd end = run_steps(settings_, cells(), out_, work);
    if (end.aborted) return kExitRuntime;
    return finish(end);
  }

 private:
  double cells() const { return double(p_.domain[0]) * p_.domain[1] * p_.domain[2]; }

  bool build() {
    try {
      comm_ = std::make_unique<Comm>(MPI_COMM_WORLD, p_.domain, p_.periodic);
      solver_ = std::make_unique<Solver>(p_, *comm_);
      for (const auto& spec : specs_)
        spheres_.push_back(std::make_unique<MovingSphere>(*solver_, spec.physics));
    } catch (const std::exception& e) {
      out_.complain(e.what());
      return false;
    }
    return true;
  }

  void announce() const {
    char line[512];
    std::snprintf(line, sizeof line,
                  "lbm-mini: %s, domain %dx%dx%d on %d rank(s) as %dx%dx%d blocks, %s tau %.6g (nu %.6g",
                  run_.parameter_file.c_str(), p_.domain[0], p_.domain[1], p_.domain[2], comm_->size(),
                  comm_->dims()[0], comm_->dims()[1], comm_->dims()[2],
                  p_.collision == Collision::TRT ? "TRT" : "BGK", p_.tau, p_.viscosity());
    std::string s = line;
    if (p_.collision == Collision::TRT) {
      std::snprintf(line, sizeof line, ", tau- %.6g, Lambda %.6g", 1.0 / solver_->omega_minus(), p_.magic);
      s += line;
    }
    std::snprintf(line, sizeof line, "), %lld steps", (long long)settings_.timesteps);
    s += line;
    out_.say(s);
  }

  void choose_fields() {
    need_rho_ = sink_ && sink_->needs_field("FIELD_DENS");
    need_u_ = sink_ && sink_->needs_field("FIELD_VELOCITY");
    need_flags_ = sink_ && sink_->needs_field("FLAG_FIELD");
    if (sink_)
      out_.say(streaming_line(
          {{need_rho_, "FIELD_DENS"}, {need_u_, "FIELD_VELOCITY"}, {need_flags_, "FLAG_FIELD"}},
          "no field (the scene needs none of FIELD_DENS, FIELD_VELOCITY, FLAG_FIELD)"));
  }

  // The macroscopic fields of this step, computed at most once per step (a frame, the check and the
  // progress line all read them).
  void fresh_macroscopic() {
    if (!fresh_) solver_->compute_macroscopic();
    fresh_ = true;
  }

  void step_and_put(std::int64_t step) {
    const double t0 = MPI_Wtime();
    solver_->step();
    t_solver_ += MPI_Wtime() - t0;
    fresh_ = false;
    for (std::size_t i = 0; i < spheres_.size(); ++i)
      for (int a = 0; a < 3; ++a) force_sum_[i][a] += spheres_[i]->state().force[a];
    ++force_steps_;
    if (sink_ && sink_->begin_frame(step)) put_frame(step);
  }

  void put_frame(std::int64_t step) {
    fresh_macroscopic();
    const auto& blk = comm_->block();
    if (need_rho_) sink_->put_field("FIELD_DENS", block_field_patch(blk, solver_->density().data(), 1));
    if (need_u_) sink_->put_field("FIELD_VELOCITY", block_field_patch(blk, solver_->velocity().data(), 3));
    if (need_flags_) {
      FlagPatch fp;
      for (int a = 0; a < 3; ++a) {
        fp.lo[a] = blk.lo[a];
        fp.hi[a] = blk.hi[a];
      }
      fp.ghost = blk.ghost;
      fp.data = solver_->flags().data();
      fp.stride_x = blk.stride[0];
      fp.stride_y = blk.stride[1];
      fp.stride_z = blk.stride[2];
      sink_->put_flags("FLAG_FIELD", fp);
    }
    if (!spheres_.empty()) put_objects(step);
    sink_->end_frame();
  }

  // The states of the spheres this rank owns. The force an object's state carries: the hydrodynamic
  // force averaged over the steps since the last frame (the momentum the fluid gave it over that time, per
  // step), which the per-step momentum exchange of covered and uncovered cells makes far steadier than a
  // single step's.
  void put_objects(std::int64_t step) {
    std::vector<ObjectRecord> mine;
    for (std::size_t i = 0; i < spheres_.size(); ++i) {
      if (!spheres_[i]->owned()) continue;
      const auto& st = spheres_[i]->state();
      ObjectRecord r;
      r.id = specs_[i].physics.id;
      r.shape = 1;  // POVSTREAM_SPHERE
      r.vis_type = specs_[i].vis_type;
      r.size[0] = specs_[i].physics.radius;
      for (int a = 0; a < 3; ++a) {
        r.position[a] = st.position[a];
        r.velocity[a] = st.velocity[a];
        r.angular_velocity[a] = st.angular_velocity[a];
        r.force[a] = force_sum_[i][a] / double(std::max<std::int64_t>(force_steps_, 1));
      }
      for (int a = 0; a < 4; ++a) r.rotation[a] = st.rotation[a];
      mine.push_back(r);
    }
    std::string why;
    if (sink_->put_objects(mine.data(), mine.size(), why) && ++rejected_reports_ <= 3) {
      // The first few are told, the rest counted (the summary at the end has them all).
      std::fprintf(stderr, "lbm-mini: rank %d: step %lld: the adaptor rejected object states: %s%s\n",
                   out_.rank(), (long long)step, why.c_str(),
                   rejected_reports_ == 3 ? " (further rejections on this rank are only counted)" : "");
      std::fflush(stderr);
    }
    for (auto& f : force_sum_) f = {0, 0, 0};
    force_steps_ = 0;
  }

  std::string progress(std::int64_t step, Throughput& rate) {
    fresh_macroscopic();
    const auto d = solver_->diagnostics();
    const double mlups = rate.mlups(step);
    char line[400];
    std::snprintf(line, sizeof line, "step %lld/%lld  %.1f MLUPS  max|u| %.6g  rho %.6f..%.6f  mass %.12g",
                  (long long)step, (long long)settings_.timesteps, mlups, d.max_speed, d.min_density,
                  d.max_density, d.mass);
    std::string s = line;
    if (sink_) s += sink_progress(*sink_);
    for (std::size_t i = 0; i < spheres_.size() && i < 2; ++i) {
      const auto& st = spheres_[i]->state();
      const std::int64_t owner = comm_->min(spheres_[i]->owned() ? comm_->rank() : comm_->size());
      std::snprintf(line, sizeof line,
                    "  sphere %llu on rank %lld <%.4f,%.4f,%.4f> |U| %.4g F <%.4g,%.4g,%.4g>",
                    (unsigned long long)specs_[i].physics.id, (long long)owner, st.position[0],
                    st.position[1], st.position[2],
                    std::sqrt(st.velocity[0] * st.velocity[0] + st.velocity[1] * st.velocity[1] +
                              st.velocity[2] * st.velocity[2]),
                    st.force[0], st.force[1], st.force[2]);
      s += line;
    }
    return s;
  }

  // After the loop: the run's rate, the field dump, the objects' counts; the sink closed.
  int finish(const LoopEnd& end) {
    int exit_code = end.exit_code;
    if (const std::int64_t done = solver_->time_step(); done > 0) {
      const double t_solver_max = comm_->max(t_solver_);
      char line[300];
      std::snprintf(line, sizeof line,
                    "lbm-mini: %lld steps in %.3f s: %.2f MLUPS overall, %.2f MLUPS in the solver (%d ranks)",
                    (long long)done, end.seconds, cells() * double(done) / end.seconds / 1e6,
                    cells() * double(done) / std::max(t_solver_max, 1e-12) / 1e6, comm_->size());
      out_.say(line);
    }
    if (!run_.dump_prefix.empty()) {
      solver_->compute_macroscopic();
      const auto rho = solver_->gather_density();
      const auto u = solver_->gather_velocity();
      if (!dump_fields(run_.dump_prefix, {{".rho", &rho}, {".u", &u}}, out_) && exit_code == kExitOk)
        exit_code = kExitRuntime;
    }
    if (sink_ && !spheres_.empty()) {
      const auto st = sink_->stats();
      double counts[2] = {double(st.objects_put), double(st.objects_rejected)};
      comm_->sum_in_place(counts, 2);
      char line[200];
      std::snprintf(line, sizeof line, "lbm-mini: object states put %.0f, rejected %.0f (all ranks)",
                    counts[0], counts[1]);
      out_.say(line);
    }
    if (sink_) sink_->close();
    return exit_code;
  }

  const FlowRun& run_;
  const RunSettings& settings_;
  const povstream::lbm::Params& p_;
  const std::vector<SphereSpec>& specs_;
  const Printer out_;

  std::unique_ptr<Comm> comm_;
  std::unique_ptr<Solver> solver_;
  std::vector<std::unique_ptr<MovingSphere>> spheres_;
  std::unique_ptr<FieldSink> sink_;
  bool need_rho_ = false, need_u_ = false, need_flags_ = false;

  bool fresh_ = false;                            // the macroscopic fields are this step's
  double t_solver_ = 0;                           // this rank's time in Solver::step
  std::vector<std::array<double, 3>> force_sum_;  // per sphere, since the last frame
  std::int64_t force_steps_ = 0;
  int rejected_reports_ = 0;
};

}  // namespace

int run_flow(const FlowRun& run, const RunSettings& settings, const std::vector<SphereSpec>& spheres) {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  return Flow(run, settings, spheres, rank).run();
}

}  // namespace lbm_mini
