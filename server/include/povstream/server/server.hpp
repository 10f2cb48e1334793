#pragma once
// `povstream serve`: binds a ROUTER socket (the ranks' DEALERs dial in), gathers frames from every rank
// of a run and acknowledges them to each rank (many runs, one after another or at once, each in a
// directory of its own: run_dir.hpp; a rank of a run the server does not know is asked to say hello
// again, and the run resumes where its manifest ends), writes them (a pool of writer threads, committed in
// frame order) and renders them (render pool), each stage bounded so a slow stage pushes back on the one
// before it and, through ZeroMQ, on the adaptors' drop/block policy.
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "povstream/server/ingest_options.hpp"
#include "povstream/server/preview.hpp"
#include "povstream/server/render_pool.hpp"
#include "povstream/server/security.hpp"
#include "povstream/server/stage.hpp"

namespace povstream::server {
namespace cluster {
class Job;
}

// A render queue that renders nothing: `serve` only writes the scene unless --render says otherwise.
inline RenderQueueOptions no_render() {
  RenderQueueOptions q;
  q.backend = RenderBackend::None;
  return q;
}

struct ServeOptions {
  std::string listen = "tcp://127.0.0.1:5555";
  std::string out = "povray-out";
  // The render queue: backend (none, the default here, local or slurm), workers, settings, order,
  // retries, per-camera settings, slurm.
  RenderQueueOptions render_queue = no_render();
  bool exit_after_run = false;  // stop once every rank of the first run said goodbye (and all is written)
  std::size_t max_runs = 64;    // runs served at once; a Hello of one more is refused
  double run_idle_s = 3600;     // a run without any message this long is closed (it resumes if it comes back)
  // Each run's ingest: frames gathered at once, the frame and rank timeouts, what happens to a frame closed
  // without every rank (ingest_options.hpp). Its `instance` is the server's own.
  IngestOptions ingest;
  int writers = 2;                // writer threads: frames are written in parallel, committed in order
  std::size_t writer_queue = 64;  // complete frames waiting to be written or being written, at most
  std::size_t writer_queue_bytes = std::size_t(1) << 30;  // and their bytes (one frame always fits)
  bool write = true;  // false: gather only (benchmarks of the ingest path)
  // The stages that write a frame (empty: default_stages()); tests and benchmarks put in slow ones.
  std::function<std::vector<std::unique_ptr<Stage>>()> stages;

  CurveOptions curve;  // --key/--allow: CURVE and the allow-list (security.hpp); empty: plaintext

  // --preview DIR: a fast preview of each frame (preview.hpp); preview.dir empty: none.
  PreviewOptions preview;
  // A K-process job (`mpiexec -n K povstream serve`; cli/serve.cpp makes it): this process's part in it.
  // Null: the one server process.
  cluster::Job* job = nullptr;
};

struct ServeCounters {
  std::uint64_t messages = 0, bytes = 0, rejected = 0;
  std::uint64_t frames_written = 0, frames_discarded = 0;
  std::uint64_t frames_repeated = 0;  // already in the run's manifest: not written again
  std::uint64_t runs = 0, runs_resumed = 0, runs_live = 0;
  std::uint64_t resend_requests = 0;  // Ack{resend} sent to ranks of runs the server did not know
  std::uint64_t renders_ok = 0, renders_failed = 0;
  std::uint64_t previews_ok = 0, previews_skipped = 0, previews_failed = 0;
  std::uint64_t connections_refused = 0;  // CURVE: unknown keys, plaintext or wrong-key clients
};

class Server {
 public:
  explicit Server(ServeOptions options);
  // Serves until `stop` becomes true (or the run ends with exit_after_run). Returns 0 on success.
  int run(const std::atomic<bool>& stop);
  ServeCounters counters() const;
  // The endpoint actually bound (resolves tcp://127.0.0.1:* to a port).
  std::string bound_endpoint() const;

  class Impl;
  ~Server();

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace povstream::server
