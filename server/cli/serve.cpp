#include <spdlog/spdlog.h>

#include <chrono>
#include <memory>
#include <zmq.hpp>

#include "commands.hpp"
#include "povstream/server/server.hpp"
#include "preview_options.hpp"
#include "render_options.hpp"
#include "security_options.hpp"
#include "serve_job.hpp"
#include "signals.hpp"

namespace povstream::cli {
namespace {
constexpr double kMaxTimeout = 86400;  // seconds: --frame-timeout, --rank-timeout

// The timeouts are read in seconds and kept in milliseconds (IngestOptions).
double to_seconds(std::chrono::milliseconds t) {
  return std::chrono::duration<double>(t).count();
}
std::chrono::milliseconds from_seconds(double s) {
  return std::chrono::milliseconds(static_cast<long long>(s * 1000));
}
}  // namespace

Command add_serve(CLI::App& app) {
  auto* sub =
      app.add_subcommand("serve", "Gather frames from a running solver's ranks, write the scene, render it");
  auto o = std::make_shared<server::ServeOptions>();
  auto queue = std::make_shared<RenderQueueCli>();
  auto verbose = std::make_shared<bool>(false);
  auto preview = std::make_shared<PreviewCli>();
  auto security = std::make_shared<SecurityCli>();
  sub->add_option("--listen", o->listen,
                  "ZeroMQ endpoint to bind: tcp://HOST:PORT (PORT 1..65535, or * for any free port) or "
                  "ipc://PATH (or tcp:HOST:PORT, ipc:PATH); loopback by default")
      ->transform(endpoint())
      ->capture_default_str();
  sub->add_option("--out", o->out,
                  "output directory (Globals.inc, Cam<N>.pov, dat/, res/, png/); created if missing")
      ->required()
      ->check(not_empty("name a directory (. for the current one)"));
  sub->add_option("--writers", o->writers,
                  "writer threads: frames are written in parallel and committed in frame order (1..64)")
      ->check(int_range(1, 64))
      ->capture_default_str();
  add_render_queue_options(sub, *queue, "--render", "none");
  sub->add_flag("--exit-after-run", o->exit_after_run,
                "exit when every rank of the run has closed and all is written");
  sub->add_option(
         "--max-pending", o->ingest.max_pending,
         "frames gathered at once; beyond it the oldest is closed with what arrived, as by --frame-timeout "
         "(1.." +
             std::to_string(kMaxPending) + ")")
      ->check(int_range(1, kMaxPending))
      ->capture_default_str();
  // A rank that dies or stops sending (docs/RELIABILITY.md).
  auto frame_timeout_s = std::make_shared<double>(to_seconds(o->ingest.frame_timeout));
  auto rank_timeout_s = std::make_shared<double>(to_seconds(o->ingest.rank_timeout));
  sub->add_option("--frame-timeout", *frame_timeout_s,
                  "seconds a frame may stay incomplete after its first message; then it is closed with the "
                  "ranks' parts that arrived (see --incomplete)")
      ->check(positive_up_to(kMaxTimeout))
      ->capture_default_str();
  sub->add_option(
         "--rank-timeout", *rank_timeout_s,
         "seconds a rank may be silent (no message, no heartbeat) before frames stop waiting for it; "
         "they wait again once it sends")
      ->check(positive_up_to(kMaxTimeout))
      ->capture_default_str();
  auto incomplete = std::make_shared<std::string>("write");
  sub->add_option(
         "--incomplete", *incomplete,
         "what happens to a frame closed without every rank's part: write (marked incomplete) or skip")
      ->check(CLI::IsMember({"write", "skip"}))
      ->capture_default_str();
  sub->add_flag("-v,--verbose", *verbose, "debug messages");
  add_preview_options(sub, *preview);
  add_security_options(sub, *security);
  sub->footer(
      "Stopping: the first SIGINT (Ctrl-C) or SIGTERM reads what has already arrived for at most 2 s, writes "
      "the frames that are complete and manifest.tsv, stops the povray processes (within 2 s), prints a "
      "summary and exits 0 (slurm: the render jobs in the batch system are cancelled). A second signal exits "
      "at once with 130 (SIGINT) or 143 (SIGTERM). Each committed frame becomes one render job per camera; "
      "POV-Ray's output of each is kept in OUT/log/render_<frame>_<cam>.log, every attempt in "
      "OUT/log/jobs.tsv.\n\nSeveral processes: started by an MPI launcher (mpiexec -n K povstream serve ..., srun), the "
      "server is one job of K processes. --listen is process 0's endpoint, the one the solver knows; it hands each "
      "rank to the process of its share, and the others listen on free ports (a loopback --listen keeps them on "
      "loopback, any other address binds every interface and is advertised by the node's name). Process 0 "
      "renders, previews and writes manifest.tsv; every process writes its part of each frame, and the files "
      "are those one process writes. A signal to any process stops the job; if one process dies the job ends.");
  return {sub, [o, queue, verbose, preview, frame_timeout_s, rank_timeout_s, incomplete, security] {
            o->ingest.frame_timeout = from_seconds(*frame_timeout_s);
            o->ingest.rank_timeout = from_seconds(*rank_timeout_s);
            o->ingest.write_incomplete = *incomplete == "write";
            finish_render_queue_options(*queue, "--render");  // the backend's name parsed: a bad one exits 2
            o->render_queue = queue->queue;
            if (*verbose) spdlog::set_level(spdlog::level::debug);
            if (preview->finish()) o->preview = preview->options;
            o->curve = finish_security_options(*security, o->listen);
            ServeJob job(*o);  // under mpiexec -n K: this process's part in the job
            const auto& stop = stop_on_signals(
                "stopping: writing what has arrived (Ctrl-C again to quit at once, losing it)");
            try {
              std::unique_ptr<server::Server> s;
              try {
                s = std::make_unique<server::Server>(*o);
              } catch (const zmq::error_t& e) {
                throw std::runtime_error("cannot listen on " + o->listen + ": " + e.what());
              } catch (const std::invalid_argument& e) {
                throw UsageError(e.what());  // --preview names the output directory
              }
              return s->run(stop);
            } catch (const std::exception& e) {
              job.fail(e);  // K processes: the others would wait for this one in a collective
              throw;
            }
          }};
}

}  // namespace povstream::cli
