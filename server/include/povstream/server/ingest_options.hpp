#pragma once
// How the ingest thread treats one run's ranks and frames (`serve --max-pending --frame-timeout
// --rank-timeout --incomplete`): ServeOptions holds one, and each run's Ingest gets a copy.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace povstream::server {

struct IngestOptions {
  std::size_t max_pending = 16;  // frames gathered at once; older incomplete ones are given up
  // A frame not complete this long after its first message is closed with what arrived (a rank died or
  // stopped sending): written and marked incomplete (write_incomplete) or discarded.
  std::chrono::milliseconds frame_timeout{10000};
  // A rank silent this long (no message, not even a Heartbeat) counts as gone: frames stop waiting for it
  // until it sends again.
  std::chrono::milliseconds rank_timeout{10000};
  bool write_incomplete = true;
  std::uint64_t instance = 0;  // this server process's Ack.instance (the server sets it: random per process)
  // A K-process job (`mpiexec -n K povstream serve`): this is server process `process` of `endpoints.size()`,
  // and takes the ranks of its share (cluster::share_of); a Hello of another rank is answered with the
  // endpoint of the process that takes it. Empty: the one server process takes every rank.
  int process = 0;
  std::vector<std::string> endpoints;
};

}  // namespace povstream::server
