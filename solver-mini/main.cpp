// lbm-mini: a small D3Q19 lattice-Boltzmann solver on MPI that streams its density and velocity fields
// to a POV-Ray scene server through the povstream adaptor.
//
//   mpiexec -n 4 lbm-mini cases/canal.prm [--steps N] [--dump-fields PREFIX]
//   lbm-mini --check cases/canal.prm
//
// Exit codes of a run: 0 done; 1 a runtime failure (an adaptor call failed, the field dump could not be
// written); 2 a usage or configuration error (command line, parameter file, or an adaptor that could not
// be opened on it); 3 the run became unstable (NaN, or |u| above maxVelocity).
// Exit codes of --check (povstream check's convention): 0 valid, 2 invalid file or usage error.
#include <mpi.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "field_sink.hpp"
#include "free_surface_run.hpp"
#include "inner_block.hpp"
#include "lbm_block.hpp"
#include "povstream/config/parameter_file.hpp"
#include "povstream/config/povray_config.hpp"
#include "povstream/config/resources.hpp"
#include "povstream/lbm/moving_sphere.hpp"
#include "povstream/lbm/solver.hpp"

namespace {

using povstream::lbm::Collision;
using povstream::lbm::Comm;
using povstream::lbm::MovingSphere;
using povstream::lbm::Solver;

// povstream's convention: 0 ok, 1 runtime failure, 2 usage or configuration error; and 3 when the
// simulation itself went unstable (a runtime failure of its own kind, so scripts can tell it apart).
constexpr int kExitRuntime = 1, kExitUsage = 2, kExitUnstable = 3;
constexpr int kCheckValid = 0, kCheckInvalid = 2;

struct Options {
  std::string file;
  long long steps = -1;
  std::string dump_prefix;
  double step_time = 0;  // --step-time: each time step takes at least this long (seconds)
  bool help = false;
  bool check = false;
};

const char* kUsage =
    "usage: lbm-mini FILE.prm [--steps N] [--step-time S] [--dump-fields PREFIX]\n"
    "       lbm-mini --check FILE.prm\n"
    "  FILE.prm             parameter file with an `lbm { ... }` block (optionally `inner { sphere {...} }`\n"
    "                       with moving spheres, and `povray { ... }`)\n"
    "  --steps N            run N time steps instead of the block's `timesteps`\n"
    "  --step-time S        make every time step last at least S seconds (sleeping after it): the pace\n"
    "                       of a larger solver, so that frames reach the server as sparsely as in a real "
    "run\n"
    "  --dump-fields PREFIX write the final density to PREFIX.rho and the velocity to PREFIX.u\n"
    "                       (whole domain, raw little-endian float64, x fastest, u as ux,uy,uz per cell;\n"
    "                       a free-surface run also writes the fill levels to PREFIX.fill)\n"
    "  --check              validate the file's lbm and povray blocks and its resource files, then exit\n"
    "                       without running (no MPI needed): 0 valid, 2 invalid\n"
    "  --help               this text\n";

bool parse_args(int argc, char** argv, Options& o, std::string& error) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&](const char* what) -> const char* {
      if (i + 1 >= argc) {
        error = a + " needs " + what;
        return nullptr;
      }
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      o.help = true;
    } else if (a == "--check") {
      o.check = true;
    } else if (a == "--steps") {
      const char* v = next("a number of steps");
      if (!v) return false;
      char* end = nullptr;
      o.steps = std::strtoll(v, &end, 10);
      if (!*v || *end || o.steps < 0) {
        error = std::string("--steps: not a non-negative integer: ") + v;
        return false;
      }
    } else if (a == "--step-time") {
      const char* v = next("a number of seconds");
      if (!v) return false;
      char* end = nullptr;
      o.step_time = std::strtod(v, &end);
      if (!*v || *end || !(o.step_time >= 0 && o.step_time <= 3600)) {
        error = std::string("--step-time: not a number of seconds from 0 to 3600: ") + v;
        return false;
      }
    } else if (a == "--dump-fields") {
      const char* v = next("a file prefix");
      if (!v) return false;
      o.dump_prefix = v;
    } else if (!a.empty() && a[0] == '-') {
      error = "unknown option " + a;
      return false;
    } else if (o.file.empty()) {
      o.file = a;
    } else {
      error = "more than one parameter file: " + o.file + " and " + a;
      return false;
    }
  }
  if (!o.help && o.file.empty()) {
    error = "no parameter file given";
    return false;
  }
  return true;
}

bool write_raw(const std::string& path, const std::vector<double>& v) {
  static_assert(sizeof(double) == 8, "float64");
  const std::uint16_t probe = 1;
  const bool little = *reinterpret_cast<const unsigned char*>(&probe) == 1;
  std::ofstream out(path, std::ios::binary);
  if (!out) return false;
  if (little) {
    out.write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size() * sizeof(double)));
  } else {
    for (double d : v) {
      unsigned char b[8];
      const unsigned char* s = reinterpret_cast<const unsigned char*>(&d);
      for (int i = 0; i < 8; ++i) b[i] = s[7 - i];
      out.write(reinterpret_cast<const char*>(b), 8);
    }
  }
  return bool(out);
}

// What the inner block's expressions see: the lbm block's domain and its dx (for values without `L`).
povstream::config::Domain object_domain(const povstream::config::ParameterFile& file,
                                        const povstream::lbm::Params& p) {
  povstream::config::Domain d;
  if (auto found = povstream::config::find_domain(file)) d = *found;
  d.cells = p.domain;
  return d;
}

// lbm-mini --check: what a run would read, validated without MPI (a run would start the MPI job, decompose
// the domain and open the adaptor before a bad povray block showed). The povray block is typed against
// the domain of the lbm block, as the adaptor does in a run.
int check_file(const std::string& path) {
  namespace cfg = povstream::config;
  try {
    const auto file = cfg::ParameterFile::load(path);
    const cfg::Block* block = file.root().find_block("lbm");
    if (!block) throw cfg::ConfigError({path, 1, 1}, "no `lbm { ... }` block (see lbm-mini --help)");
    const lbm_mini::RunSettings settings = lbm_mini::read_lbm_block(*block);
    const auto& p = settings.params;
    std::printf("lbm-mini: block `%s` at %s: valid (domain %dx%dx%d, %lld steps, %s tau %.6g)\n",
                block->name.c_str(), block->where.str().c_str(), p.domain[0], p.domain[1], p.domain[2],
                (long long)settings.timesteps, p.collision == Collision::TRT ? "TRT" : "BGK", p.tau);
    for (const auto& s : lbm_mini::read_inner_blocks(file.root(), object_domain(file, p), p))
      std::printf(
          "lbm-mini: sphere %llu at %s: valid (radius %.6g at <%.6g,%.6g,%.6g>, %s, povvistype %d)\n",
          (unsigned long long)s.physics.id, s.where.str().c_str(), s.physics.radius, s.physics.position[0],
          s.physics.position[1], s.physics.position[2],
          s.physics.motion == povstream::lbm::MovingSphereParams::Motion::Free ? "free" : "prescribed",
          s.vis_type);
    if (const auto& fs = settings.free_surface)
      std::printf("lbm-mini: free surface: %zu liquid box(es), gravity <%g,%g,%g>, gasDensity %g\n",
                  fs->liquid.size(), fs->gravity[0], fs->gravity[1], fs->gravity[2], fs->gas_density);
    const cfg::Block* pov = file.root().find_block("povray");
    if (pov) {
      cfg::Domain d;
      d.cells = p.domain;
      auto c = cfg::load_povray(file, d);
      cfg::check_resources(c, path, cfg::find_povray_library_path());
      for (const auto& df : c.densfields)
        if (df.field != "FIELD_DENS" && df.field != "FIELD_VELOCITY")
          c.warnings.push_back(df.where.str() + ": warning: lbm-mini does not produce " + df.field +
                               " (it streams FIELD_DENS and FIELD_VELOCITY)");
      for (const auto& cf : c.cellfields) {
        if (cf.field != "FLAG_FIELD") {
          c.warnings.push_back(cf.where.str() + ": warning: lbm-mini does not produce the flag field " +
                               cf.field + " (its flag field is FLAG_FIELD)");
          continue;
        }
        // lbm-mini names its flags (povstream_name_flag): a name it does not give fails the run's first
        // put_flags, so say it now, as the adaptor would.
        std::vector<cfg::SolverFlag> names;
        for (const auto& f : povstream::lbm::kFlagNames) names.push_back({f.name, f.bits});
        for (const auto& f : cf.flags) {
          std::string why;
          if (cfg::resolve_flag(f, cf.field, names, why) == 0) throw cfg::ConfigError(f.where, why);
        }
      }
      std::printf(
          "lbm-mini: block `%s` at %s: valid (%zu DensField(s), %zu camera(s), %zu resource(s) found)\n",
          pov->name.c_str(), pov->where.str().c_str(), c.densfields.size(), c.cameras.size(),
          c.resources.size());
      if (c.freesurface && !settings.free_surface)
        c.warnings.push_back(
            c.freesurface->where.str() +
            ": warning: lbm-mini streams fill levels only in a free-surface run (`liquid { }` in "
            "the lbm block): this scene's free surface stays empty");
      if (settings.free_surface && !c.freesurface)
        c.warnings.push_back(path +
                             ": warning: a free-surface run without a `freesurface { }` block: the fill "
                             "levels are not streamed");
      for (const std::string& w : c.warnings) std::printf("%s\n", w.c_str());
    } else {
      std::printf("lbm-mini: %s: no povray block: a run goes without visualization\n", path.c_str());
    }
    for (const cfg::Block& b : file.root().blocks) {
      const std::string name = cfg::canonical_name(b.name);
      if (name == "freesurface" && pov)
        std::printf("lbm-mini: block `%s` at %s: valid (with the povray block)\n", b.name.c_str(),
                    b.where.str().c_str());
      else if (name != "lbm" && name != "povray" && name != "inner")
        std::printf("lbm-mini: block `%s` at %s: not checked (lbm-mini reads only lbm, inner and povray)\n",
                    b.name.c_str(), b.where.str().c_str());
    }
    return kCheckValid;
  } catch (const cfg::ConfigError& e) {
    std::fflush(stdout);  // what was valid comes before the error, also when both go to one pipe
    std::fprintf(stderr, "lbm-mini: %s\n", e.what());
    return kCheckInvalid;
  }
}

// Handles `--check` before MPI_Init, so it works on a login node without mpiexec and starts no MPI job.
bool wants_check(int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    if (std::string(argv[i]) == "--check") return true;
  return false;
}

int check_main(int argc, char** argv) {
  Options opt;
  std::string error;
  if (!parse_args(argc, argv, opt, error)) {
    std::fprintf(stderr, "lbm-mini: %s\n%s", error.c_str(), kUsage);
    return kCheckInvalid;
  }
  if (opt.help) {
    std::printf("%s", kUsage);
    return kCheckValid;
  }
  return check_file(opt.file);
}

class Printer {
 public:
  explicit Printer(int rank) : rank_(rank) {}
  int rank_;
  void say(const std::string& s) const {
    if (rank_ == 0) std::fprintf(stdout, "%s\n", s.c_str()), std::fflush(stdout);
  }
  void complain(const std::string& s) const {
    if (rank_ == 0) std::fprintf(stderr, "lbm-mini: %s\n", s.c_str()), std::fflush(stderr);
  }
};

int run(int argc, char** argv) {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  Printer out(rank);

  Options opt;
  std::string error;
  if (!parse_args(argc, argv, opt, error)) {
    out.complain(error);
    if (rank == 0) std::fputs(kUsage, stderr);
    return kExitUsage;
  }
  if (opt.help) {
    if (rank == 0)
      std::printf("%s\n%s\n%s", kUsage, lbm_mini::lbm_block_help(), lbm_mini::inner_block_help());
    return 0;
  }

  // Every rank reads the (small) file itself: the same text gives the same decisions everywhere.
  lbm_mini::RunSettings settings;
  std::vector<lbm_mini::SphereSpec> sphere_specs;
  bool has_povray = false, has_freesurface = false;
  try {
    const auto file = povstream::config::ParameterFile::load(opt.file);
    const auto* block = file.root().find_block("lbm");
    if (!block)
      throw povstream::config::ConfigError({opt.file, 1, 1}, "no `lbm { ... }` block (see lbm-mini --help)");
    settings = lbm_mini::read_lbm_block(*block);
    sphere_specs =
        lbm_mini::read_inner_blocks(file.root(), object_domain(file, settings.params), settings.params);
    has_povray = file.root().find_block("povray") != nullptr;
    has_freesurface = file.root().find_block("freesurface") != nullptr;
  } catch (const povstream::config::ConfigError& e) {
    out.complain(e.what());
    return kExitUsage;
  }
  if (opt.steps >= 0) settings.timesteps = opt.steps;
  settings.step_time = opt.step_time;
  if (settings.free_surface && !sphere_specs.empty()) {
    out.complain(opt.file +
                 ": moving spheres (`inner { sphere { } }`) and a free surface (the lbm block's "
                 "liquid boxes) cannot be combined in one run");
    return kExitUsage;
  }
  if (settings.free_surface)
    return lbm_mini::run_free_surface({opt.file, opt.dump_prefix, has_povray, has_freesurface}, settings);
  const auto& p = settings.params;

  std::unique_ptr<Comm> comm;
  std::unique_ptr<Solver> solver;
  std::vector<std::unique_ptr<MovingSphere>> spheres;
  try {
    comm = std::make_unique<Comm>(MPI_COMM_WORLD, p.domain, p.periodic);
    solver = std::make_unique<Solver>(p, *comm);
    for (const auto& spec : sphere_specs)
      spheres.push_back(std::make_unique<MovingSphere>(*solver, spec.physics));
  } catch (const std::exception& e) {
    out.complain(e.what());
    return kExitUsage;
  }
  const auto& blk = comm->block();

  {
    char line[512];
    std::snprintf(line, sizeof line,
                  "lbm-mini: %s, domain %dx%dx%d on %d rank(s) as %dx%dx%d blocks, %s tau %.6g (nu %.6g",
                  opt.file.c_str(), p.domain[0], p.domain[1], p.domain[2], comm->size(), comm->dims()[0],
                  comm->dims()[1], comm->dims()[2], p.collision == Collision::TRT ? "TRT" : "BGK", p.tau,
                  p.viscosity());
    std::string s = line;
    if (p.collision == Collision::TRT) {
      std::snprintf(line, sizeof line, ", tau- %.6g, Lambda %.6g", 1.0 / solver->omega_minus(), p.magic);
      s += line;
    }
    std::snprintf(line, sizeof line, "), %lld steps", (long long)settings.timesteps);
    s += line;
    out.say(s);
  }

  std::unique_ptr<lbm_mini::FieldSink> sink;
  if (has_povray) {
    sink = lbm_mini::open_povstream_sink(opt.file, MPI_COMM_WORLD, p.domain.data(), error);
    if (!sink) {
      out.complain("cannot open the povstream adaptor: " + error);
      return kExitUsage;  // its configuration or endpoint: open makes no connection that could fail
    }
  } else {
    out.say("lbm-mini: no povray block: running without visualization");
  }
  const bool need_rho = sink && sink->needs_field("FIELD_DENS");
  const bool need_u = sink && sink->needs_field("FIELD_VELOCITY");
  const bool need_flags = sink && sink->needs_field("FLAG_FIELD");
  if (sink)
    out.say(std::string("lbm-mini: streaming") + (need_rho ? " FIELD_DENS" : "") +
            (need_u ? " FIELD_VELOCITY" : "") + (need_flags ? " FLAG_FIELD" : "") +
            (need_rho || need_u || need_flags
                 ? ""
                 : " no field (the scene needs none of FIELD_DENS, FIELD_VELOCITY, FLAG_FIELD)"));

  auto patch = [&](const double* data, int comps) { return lbm_mini::block_field_patch(blk, data, comps); };

  // The force an object's state carries: the hydrodynamic force averaged over the steps since the last
  // frame (the momentum the fluid gave it over that time, per step), which the per-step momentum
  // exchange of covered and uncovered cells makes far steadier than a single step's.
  std::vector<std::array<double, 3>> force_sum(spheres.size(), {0, 0, 0});
  std::int64_t force_steps = 0;
  int rejected_reports = 0;
  auto put_objects = [&](std::int64_t step) {
    std::vector<lbm_mini::ObjectRecord> mine;
    for (std::size_t i = 0; i < spheres.size(); ++i) {
      if (!spheres[i]->owned()) continue;
      const auto& st = spheres[i]->state();
      lbm_mini::ObjectRecord r;
      r.id = sphere_specs[i].physics.id;
      r.shape = 1;  // POVSTREAM_SPHERE
      r.vis_type = sphere_specs[i].vis_type;
      r.size[0] = sphere_specs[i].physics.radius;
      for (int a = 0; a < 3; ++a) {
        r.position[a] = st.position[a];
        r.velocity[a] = st.velocity[a];
        r.angular_velocity[a] = st.angular_velocity[a];
        r.force[a] = force_sum[i][a] / double(std::max<std::int64_t>(force_steps, 1));
      }
      for (int a = 0; a < 4; ++a) r.rotation[a] = st.rotation[a];
      mine.push_back(r);
    }
    std::string why;
    if (sink->put_objects(mine.data(), mine.size(), why) && ++rejected_reports <= 3) {
      // The first few are told, the rest counted (the summary at the end has them all).
      std::fprintf(stderr, "lbm-mini: rank %d: step %lld: the adaptor rejected object states: %s%s\n", rank,
                   (long long)step, why.c_str(),
                   rejected_reports == 3 ? " (further rejections on this rank are only counted)" : "");
      std::fflush(stderr);
    }
    for (auto& f : force_sum) f = {0, 0, 0};
    force_steps = 0;
  };

  const double cells = double(p.domain[0]) * p.domain[1] * p.domain[2];
  double t_solver = 0;  // this rank's time in Solver::step
  const double t_start = MPI_Wtime();
  double t_last = t_start;
  std::int64_t step_last = 0;
  int exit_code = 0;
  try {
    for (std::int64_t step = 1; step <= settings.timesteps; ++step) {
      const double t0 = MPI_Wtime();
      solver->step();
      t_solver += MPI_Wtime() - t0;
      for (std::size_t i = 0; i < spheres.size(); ++i)
        for (int a = 0; a < 3; ++a) force_sum[i][a] += spheres[i]->state().force[a];
      ++force_steps;
      bool fresh = false;  // macroscopic fields computed for this step
      if (sink && sink->begin_frame(step)) {
        solver->compute_macroscopic();
        fresh = true;
        if (need_rho) sink->put_field("FIELD_DENS", patch(solver->density().data(), 1));
        if (need_u) sink->put_field("FIELD_VELOCITY", patch(solver->velocity().data(), 3));
        if (need_flags) {
          lbm_mini::FlagPatch fp;
          for (int a = 0; a < 3; ++a) {
            fp.lo[a] = blk.lo[a];
            fp.hi[a] = blk.hi[a];
          }
          fp.ghost = blk.ghost;
          fp.data = solver->flags().data();
          fp.stride_x = blk.stride[0];
          fp.stride_y = blk.stride[1];
          fp.stride_z = blk.stride[2];
          sink->put_flags("FLAG_FIELD", fp);
        }
        if (!spheres.empty()) put_objects(step);
        sink->end_frame();
      }
      const bool last = step == settings.timesteps;
      if (step % settings.check_every == 0 || last) {
        if (!fresh) solver->compute_macroscopic();
        fresh = true;
        if (auto bad = solver->check()) {
          out.complain(bad->message() + " - stopping");
          exit_code = kExitUnstable;
          break;
        }
      }
      if (step % settings.progress_every == 0 || last) {
        if (!fresh) solver->compute_macroscopic();
        const auto d = solver->diagnostics();
        const double now = MPI_Wtime();
        const double mlups = cells * double(step - step_last) / std::max(now - t_last, 1e-12) / 1e6;
        t_last = now;
        step_last = step;
        char line[400];
        std::snprintf(line, sizeof line,
                      "step %lld/%lld  %.1f MLUPS  max|u| %.6g  rho %.6f..%.6f  mass %.12g", (long long)step,
                      (long long)settings.timesteps, mlups, d.max_speed, d.min_density, d.max_density,
                      d.mass);
        std::string s = line;
        if (sink) {
          const auto st = sink->stats();
          std::snprintf(line, sizeof line, "  frames delivered %llu dropped %llu  adaptor %.2f ms/frame",
                        (unsigned long long)st.frames_delivered, (unsigned long long)st.frames_dropped,
                        st.frames_produced ? 1e3 * st.seconds / double(st.frames_produced) : 0.0);
          s += line;
        }
        for (std::size_t i = 0; i < spheres.size() && i < 2; ++i) {
          const auto& st = spheres[i]->state();
          const std::int64_t owner = comm->min(spheres[i]->owned() ? comm->rank() : comm->size());
          std::snprintf(line, sizeof line,
                        "  sphere %llu on rank %lld <%.4f,%.4f,%.4f> |U| %.4g F <%.4g,%.4g,%.4g>",
                        (unsigned long long)sphere_specs[i].physics.id, (long long)owner, st.position[0],
                        st.position[1], st.position[2],
                        std::sqrt(st.velocity[0] * st.velocity[0] + st.velocity[1] * st.velocity[1] +
                                  st.velocity[2] * st.velocity[2]),
                        st.force[0], st.force[1], st.force[2]);
          s += line;
        }
        out.say(s);
      }
      lbm_mini::pace_step(t0, settings.step_time);
    }
  } catch (const std::exception& e) {
    // An adaptor call failed on this rank; the others may already wait in the next halo exchange.
    std::fprintf(stderr, "lbm-mini: rank %d: %s\n", rank, e.what());
    std::fflush(stderr);
    MPI_Abort(MPI_COMM_WORLD, kExitRuntime);
    return kExitRuntime;
  }
  const double t_total = MPI_Wtime() - t_start;
  const std::int64_t done = solver->time_step();
  if (done > 0) {
    double t_solver_max = comm->max(t_solver);
    char line[300];
    std::snprintf(line, sizeof line,
                  "lbm-mini: %lld steps in %.3f s: %.2f MLUPS overall, %.2f MLUPS in the solver (%d ranks)",
                  (long long)done, t_total, cells * double(done) / t_total / 1e6,
                  cells * double(done) / std::max(t_solver_max, 1e-12) / 1e6, comm->size());
    out.say(line);
  }

  if (!opt.dump_prefix.empty()) {
    solver->compute_macroscopic();
    const auto rho = solver->gather_density();
    const auto u = solver->gather_velocity();
    if (rank == 0) {
      if (!write_raw(opt.dump_prefix + ".rho", rho) || !write_raw(opt.dump_prefix + ".u", u)) {
        out.complain("cannot write " + opt.dump_prefix + ".rho/.u");
        if (exit_code == 0) exit_code = kExitRuntime;
      }
    }
  }
  if (sink && !spheres.empty()) {
    const auto st = sink->stats();
    double counts[2] = {double(st.objects_put), double(st.objects_rejected)};
    comm->sum_in_place(counts, 2);
    char line[200];
    std::snprintf(line, sizeof line, "lbm-mini: object states put %.0f, rejected %.0f (all ranks)", counts[0],
                  counts[1]);
    out.say(line);
  }
  if (sink) sink->close();
  return exit_code;
}

}  // namespace

int main(int argc, char** argv) {
  if (wants_check(argc, argv)) return check_main(argc, argv);
  MPI_Init(&argc, &argv);
  int code = 0;
  try {
    code = run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lbm-mini: %s\n", e.what());
    code = 1;
  }
  MPI_Finalize();
  return code;
}
