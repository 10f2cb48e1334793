// `--render slurm`: one render = one sbatch job running povray in the output directory (which the
// cluster's nodes share with this process), followed with squeue until it left the queue, its end state
// and exit status read from `scontrol show job` (or sacct once slurmctld has forgotten it). The picture is
// renamed into png/ here, after the job succeeded, so png/ never holds a partial picture.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>
#include <sstream>
#include <thread>

#include "povstream/scene/atomic_file.hpp"
#include "povstream/server/process.hpp"
#include "render_backend.hpp"

namespace povstream::server::detail {
namespace fs = std::filesystem;

namespace {

constexpr std::chrono::seconds kCommandTimeout{60};  // one sbatch/squeue/scontrol call, at most
constexpr int kQueryFailuresTolerated = 120;         // consecutive failed squeue calls before giving up
constexpr std::chrono::seconds kCancelWait{30};      // for a cancelled job to leave the queue

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t\r\n") - a + 1);
}

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

ProcessResult run(const std::vector<std::string>& argv, const std::string& cwd) {
  return run_process(argv, cwd, kCommandTimeout);
}

bool terminal(const std::string& state) {
  static const std::set<std::string> kEnd{"COMPLETED",     "CANCELLED",    "FAILED",    "TIMEOUT",
                                          "NODE_FAIL",     "PREEMPTED",    "BOOT_FAIL", "DEADLINE",
                                          "OUT_OF_MEMORY", "SPECIAL_EXIT", "REVOKED"};
  return kEnd.count(state.substr(0, state.find(' '))) > 0;
}

// "KEY=VALUE" out of `scontrol -o show job` output; "" if absent.
std::string field(const std::string& text, const std::string& key) {
  std::istringstream in(text);
  std::string word;
  while (in >> word)
    if (word.compare(0, key.size() + 1, key + "=") == 0) return word.substr(key.size() + 1);
  return "";
}

struct End {
  std::string state = "UNKNOWN";
  int exit = -1, signal = 0;
  std::string how;  // why the state is unknown
};

void parse_exit(const std::string& code, End& e) {  // "A:B"
  const auto colon = code.find(':');
  try {
    e.exit = std::stoi(code.substr(0, colon));
    if (colon != std::string::npos) e.signal = std::stoi(code.substr(colon + 1));
  } catch (const std::exception&) {
  }
}

End job_end(const std::string& id, const std::string& cwd) {
  End e;
  const ProcessResult s = run({"scontrol", "-o", "show", "job", id}, cwd);
  if (s.exit_code == 0 && !field(s.output, "JobState").empty()) {
    e.state = field(s.output, "JobState");
    parse_exit(field(s.output, "ExitCode"), e);
    return e;
  }
  // Forgotten by slurmctld (MinJobAge): the accounting database knows, when there is one.
  const ProcessResult a = run({"sacct", "-n", "-X", "-P", "-j", id, "-o", "State,ExitCode"}, cwd);
  const std::string line = trim(a.output.substr(0, a.output.find('\n')));
  if (a.exit_code == 0 && line.find('|') != std::string::npos) {
    e.state = trim(line.substr(0, line.find('|')));
    e.state = e.state.substr(0, e.state.find(' '));  // "CANCELLED by 0"
    parse_exit(line.substr(line.find('|') + 1), e);
    return e;
  }
  e.how = "scontrol: " + trim(s.output) + "; sacct: " + trim(a.output);
  return e;
}

}  // namespace

RenderOutcome render_slurm(const std::string& out_dir, const RenderJob& job, const RenderSettings& s,
                           const SlurmSettings& slurm, const std::atomic<bool>& cancel) {
  RenderOutcome o;
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path out = fs::absolute(out_dir);
  std::error_code ec;
  fs::create_directories(out / "png", ec);
  fs::create_directories(out / "log", ec);
  const std::string tmp_rel = temporary_png(job);
  const auto argv = povray_argv(job, s, tmp_rel);
  o.command = join_command(argv);
  const std::string stem = "render_" + std::to_string(job.frame) + "_" + std::to_string(job.camera);
  const fs::path script = out / "log" / (stem + ".sbatch");
  const fs::path output = out / "log" / ("." + stem + "." + std::to_string(job.attempt) + ".out");
  {
    std::ostringstream f;
    f << "#!/bin/sh\n# povstream render job: camera " << job.camera << ", frame " << job.frame
      << " (written by povstream; runs in the output directory)\ncd " << quote(out.string())
      << " || exit 111\n";
    for (const auto& a : argv) f << quote(a) << ' ';
    f << "\n";
    try {
      // Whole or not at all: a script cut off by a full disk must not be submitted.
      const std::string text = f.str();
      scene::write_file_atomic(script.string(), text.data(), text.size());
    } catch (const std::exception& e) {
      o.state = "SUBMIT_FAILED";
      o.error = std::string("cannot write the batch script: ") + e.what();
      return o;
    }
  }
  fs::remove(output, ec);
  const long minutes = std::max<long>(1, static_cast<long>(std::ceil(s.timeout.count() / 60000.0)));
  std::vector<std::string> sbatch{
      "sbatch",
      "--parsable",
      "--job-name=povstream-" + std::to_string(job.frame) + "-" + std::to_string(job.camera),
      "--chdir=" + out.string(),
      "--output=" + output.string(),
      "--ntasks=1",
      "--cpus-per-task=" + std::to_string(std::max(1, s.threads)),
      "--time=" + std::to_string(minutes)};
  if (!slurm.partition.empty()) sbatch.push_back("--partition=" + slurm.partition);
  sbatch.insert(sbatch.end(), slurm.sbatch_args.begin(), slurm.sbatch_args.end());
  sbatch.push_back(script.string());
  const auto finish = [&](RenderOutcome& r) -> RenderOutcome& {
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
  };
  const ProcessResult sub = run(sbatch, out.string());
  o.job_id = trim(sub.output.substr(0, sub.output.find(';')));
  if (sub.exit_code != 0 || o.job_id.empty() ||
      o.job_id.find_first_not_of("0123456789_") != std::string::npos) {
    o.state = "SUBMIT_FAILED";
    o.error = "sbatch failed (exit " + std::to_string(sub.exit_code) + "): " + trim(sub.output);
    o.job_id.clear();
    return finish(o);
  }

  // Until the job has left the queue (or we were told to stop).
  int query_failures = 0;
  bool cancelled = false;
  for (;;) {
    for (auto waited = std::chrono::milliseconds(0); waited < slurm.poll && !cancel;
         waited += std::chrono::milliseconds(100))
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (cancel) {
      run({"scancel", o.job_id}, out.string());
      cancelled = true;
      const auto until = std::chrono::steady_clock::now() + kCancelWait;
      while (std::chrono::steady_clock::now() < until) {
        const ProcessResult q = run({"squeue", "-h", "-j", o.job_id, "-o", "%T"}, out.string());
        if (q.exit_code != 0 || trim(q.output).empty() || terminal(trim(q.output))) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
      }
      break;
    }
    const ProcessResult q = run({"squeue", "-h", "-j", o.job_id, "-o", "%T"}, out.string());
    const std::string state = trim(q.output);
    if (q.exit_code == 0 && !state.empty() && !terminal(state)) {
      query_failures = 0;
      continue;
    }
    // squeue fails for a job id slurmctld no longer knows (gone), and when slurmctld is unreachable.
    if (q.exit_code != 0 && q.output.find("Invalid job id") == std::string::npos &&
        ++query_failures < kQueryFailuresTolerated)
      continue;
    break;
  }

  const End end = job_end(o.job_id, out.string());
  try {
    o.output = scene::read_file(output.string());
  } catch (const std::runtime_error&) {
    // no output file: the job never started
  }
  fs::remove(output, ec);
  o.state = cancelled ? "CANCELLED" : end.state;
  o.exit_code = end.exit;
  const fs::path tmp = out / tmp_rel;
  if (cancelled) {
    remove_temporary_png(tmp.string());
    o.error = "cancelled";
    return finish(o);
  }
  const std::string bad = fs::exists(tmp) ? png_problem(tmp.string()) : "povray wrote no picture";
  if (end.state == "COMPLETED" && end.exit == 0 && bad.empty()) {
    fs::rename(tmp, out / png_path(job.camera, job.frame), ec);
    if (!ec) return finish(o);
    remove_temporary_png(tmp.string());
    o.state = "FAILED";
    o.error = "cannot rename " + tmp_rel + ": " + ec.message();
    return finish(o);
  }
  remove_temporary_png(tmp.string());
  std::string why = "slurm job " + o.job_id + " " + end.state;
  if (end.exit >= 0) why += " (exit " + std::to_string(end.exit) + ")";
  if (end.signal) why += " (signal " + std::to_string(end.signal) + ")";
  if (!end.how.empty()) why += " (" + end.how + ")";
  if (end.state == "COMPLETED" && end.exit == 0) why += ": " + bad;
  const std::string lines = trim(o.output).empty() ? std::string() : error_lines(o.output);
  o.error = why + (lines.empty() ? "" : ": " + lines);
  return finish(o);
}

}  // namespace povstream::server::detail
