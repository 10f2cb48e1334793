#include "run_common.hpp"

#include <mpi.h>

#include <algorithm>
#include <cstdio>
#include <exception>
#include <fstream>

namespace lbm_mini {
namespace {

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

}  // namespace

void Printer::say(const std::string& s) const {
  if (rank_ == 0) std::fprintf(stdout, "%s\n", s.c_str()), std::fflush(stdout);
}

void Printer::complain(const std::string& s) const {
  if (rank_ == 0) std::fprintf(stderr, "lbm-mini: %s\n", s.c_str()), std::fflush(stderr);
}

std::optional<std::unique_ptr<FieldSink>> open_sink(const std::string& parameter_file, bool has_povray,
                                                    const int domain[3], const Printer& out) {
  if (!has_povray) {
    out.say("lbm-mini: no povray block: running without visualization");
    return std::unique_ptr<FieldSink>();
  }
  std::string error;
  auto sink = open_povstream_sink(parameter_file, MPI_COMM_WORLD, domain, error);
  if (!sink) {
    out.complain("cannot open the povstream adaptor: " + error);
    return std::nullopt;  // its configuration or endpoint: open makes no connection that could fail
  }
  return sink;
}

std::string streaming_line(const std::vector<std::pair<bool, const char*>>& streams, const char* none) {
  std::string names;
  for (const auto& [on, name] : streams)
    if (on) names += std::string(" ") + name;
  return "lbm-mini: streaming" + (names.empty() ? std::string(" ") + none : names);
}

std::string sink_progress(const FieldSink& sink) {
  const auto st = sink.stats();
  char line[400];
  std::snprintf(line, sizeof line, "  frames delivered %llu dropped %llu  adaptor %.2f ms/frame",
                (unsigned long long)st.frames_delivered, (unsigned long long)st.frames_dropped,
                st.frames_produced ? 1e3 * st.seconds / double(st.frames_produced) : 0.0);
  return line;
}

double Throughput::mlups(std::int64_t step) {
  const double now = MPI_Wtime();
  const double mlups = cells_ * double(step - step_last_) / std::max(now - t_last_, 1e-12) / 1e6;
  t_last_ = now;
  step_last_ = step;
  return mlups;
}

LoopEnd run_steps(const RunSettings& settings, double cells, const Printer& out, const StepWork& work) {
  LoopEnd end;
  const double t_start = MPI_Wtime();
  Throughput rate(cells, t_start);
  try {
    for (std::int64_t step = 1; step <= settings.timesteps; ++step) {
      const double t0 = MPI_Wtime();
      work.step(step);
      const bool last = step == settings.timesteps;
      if (step % settings.check_every == 0 || last) {
        if (const auto why = work.unstable()) {
          out.complain(*why + " - stopping");
          end.exit_code = kExitUnstable;
          break;
        }
      }
      if (step % settings.progress_every == 0 || last) out.say(work.progress(step, rate));
      pace_step(t0, settings.step_time);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lbm-mini: rank %d: %s\n", out.rank(), e.what());
    std::fflush(stderr);
    MPI_Abort(MPI_COMM_WORLD, kExitRuntime);
    end.aborted = true;
    return end;
  }
  end.seconds = MPI_Wtime() - t_start;
  return end;
}

bool dump_fields(const std::string& prefix,
                 const std::vector<std::pair<const char*, const std::vector<double>*>>& fields,
                 const Printer& out) {
  if (out.rank() != 0) return true;
  std::string names;
  bool written = true;
  for (const auto& [suffix, values] : fields) {
    names += (names.empty() ? prefix : "/") + suffix;
    written = written && write_raw(prefix + suffix, *values);
  }
  if (!written) out.complain("cannot write " + names);
  return written;
}

}  // namespace lbm_mini
