#include "serve_job.hpp"

#include <spdlog/spdlog.h>

#include <cstdlib>
#include <iostream>
#include <stdexcept>
#include <string>

#include "cluster/job.hpp"
#include "commands.hpp"

namespace povstream::cli {
namespace {

int env_int(const char* name) {
  const char* v = std::getenv(name);
  return v ? std::atoi(v) : 0;
}

// Another server process's endpoint, from process 0's --listen: a loopback address stays (one node), any
// other binds every interface and is advertised by the node's name (server.cpp), so that the job can span
// nodes; a free port each; ipc:// gets the process number appended.
std::string others_endpoint(const std::string& listen, int process) {
  if (listen.rfind("ipc://", 0) == 0) return listen + "." + std::to_string(process);
  const std::size_t colon = listen.rfind(':');
  if (listen.rfind("tcp://", 0) != 0 || colon == std::string::npos || colon < 6) return listen;
  const std::string host = listen.substr(6, colon - 6);
  const bool loopback = host.rfind("127.", 0) == 0 || host == "localhost" || host == "[::1]";
  return "tcp://" + (loopback ? host : std::string("*")) + ":*";
}

}  // namespace

bool launched_as_mpi_job() {
  return env_int("OMPI_COMM_WORLD_SIZE") > 1 || env_int("PMI_SIZE") > 1 ||
         (std::getenv("PMIX_RANK") && env_int("SLURM_NTASKS") > 1);
}

ServeJob::ServeJob(server::ServeOptions& o) {
  if (!launched_as_mpi_job()) return;
  int provided = 0;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_MULTIPLE, &provided);
  mpi_ = true;
  if (provided < MPI_THREAD_MULTIPLE)
    throw std::runtime_error(
        "this MPI library does not support MPI_THREAD_MULTIPLE, which a K-process "
        "povstream serve needs (the frames' writers and the job's control channel)");
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (size <= 1) return;
  spdlog::set_pattern("[%Y-%m-%d %H:%M:%S.%e] [%l] [server process " + std::to_string(rank) + "] %v");
  job_ = std::make_unique<server::cluster::Job>(MPI_COMM_WORLD,
                                                static_cast<int>(std::min<std::size_t>(o.max_runs, 64)));
  o.job = job_.get();
  if (rank != 0) {
    o.listen = others_endpoint(o.listen, rank);
    o.render_queue = server::no_render();  // process 0 renders
    o.preview = {};
  }
}

void ServeJob::fail(const std::exception& e) {
  if (!job_) return;
  const int code = dynamic_cast<const UsageError*>(&e) ? kExitUsage : kExitFailed;
  std::cerr << "povstream serve: error: " << e.what() << " (server process " << job_->process() << " of "
            << job_->processes() << ": the job ends)" << std::endl;
  MPI_Abort(MPI_COMM_WORLD, code);
}

ServeJob::~ServeJob() {
  if (!mpi_) return;
  if (job_) MPI_Barrier(MPI_COMM_WORLD);  // every process has written its part of every frame
  job_.reset();
  MPI_Finalize();
}

}  // namespace povstream::cli
