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

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <optional>
#include <string>
#include <vector>

#include "flow_run.hpp"
#include "free_surface_run.hpp"
#include "inner_block.hpp"
#include "lbm_block.hpp"
#include "povstream/config/parameter_file.hpp"
#include "povstream/config/povray_config.hpp"
#include "povstream/config/resources.hpp"
#include "povstream/lbm/solver.hpp"
#include "run_common.hpp"

namespace {

using lbm_mini::kExitUsage;
using povstream::lbm::Collision;

// The exit codes of a run are run_common.hpp's; --check has povstream check's.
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

// What a run reads before MPI work starts: the command line and the parameter file.
struct RunInput {
  Options opt;
  lbm_mini::RunSettings settings;
  std::vector<lbm_mini::SphereSpec> spheres;
  bool has_povray = false, has_freesurface = false;
};

// Reads the command line and the file (every rank itself: the same text gives the same decisions
// everywhere). An exit code when the run ends here (--help, a usage or configuration error: said).
std::optional<int> read_input(int argc, char** argv, const lbm_mini::Printer& out, RunInput& in) {
  std::string error;
  if (!parse_args(argc, argv, in.opt, error)) {
    out.complain(error);
    if (out.rank() == 0) std::fputs(kUsage, stderr);
    return kExitUsage;
  }
  if (in.opt.help) {
    if (out.rank() == 0)
      std::printf("%s\n%s\n%s", kUsage, lbm_mini::lbm_block_help(), lbm_mini::inner_block_help());
    return 0;
  }
  try {
    const auto file = povstream::config::ParameterFile::load(in.opt.file);
    const auto* block = file.root().find_block("lbm");
    if (!block)
      throw povstream::config::ConfigError({in.opt.file, 1, 1},
                                           "no `lbm { ... }` block (see lbm-mini --help)");
    in.settings = lbm_mini::read_lbm_block(*block);
    in.spheres =
        lbm_mini::read_inner_blocks(file.root(), object_domain(file, in.settings.params), in.settings.params);
    in.has_povray = file.root().find_block("povray") != nullptr;
    in.has_freesurface = file.root().find_block("freesurface") != nullptr;
  } catch (const povstream::config::ConfigError& e) {
    out.complain(e.what());
    return kExitUsage;
  }
  if (in.opt.steps >= 0) in.settings.timesteps = in.opt.steps;
  in.settings.step_time = in.opt.step_time;
  if (in.settings.free_surface && !in.spheres.empty()) {
    out.complain(in.opt.file +
                 ": moving spheres (`inner { sphere { } }`) and a free surface (the lbm block's "
                 "liquid boxes) cannot be combined in one run");
    return kExitUsage;
  }
  return std::nullopt;
}

int run(int argc, char** argv) {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  const lbm_mini::Printer out(rank);
  RunInput in;
  if (const auto code = read_input(argc, argv, out, in)) return *code;
  if (in.settings.free_surface)
    return lbm_mini::run_free_surface({in.opt.file, in.opt.dump_prefix, in.has_povray, in.has_freesurface},
                                      in.settings);
  return lbm_mini::run_flow({in.opt.file, in.opt.dump_prefix, in.has_povray}, in.settings, in.spheres);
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
    code = lbm_mini::kExitRuntime;
  }
  MPI_Finalize();
  return code;
}
