#pragma once
// `povstream serve` started as an MPI job of K processes (mpiexec -n K, srun): MPI, this process's part in
// the job (cluster::Job) and the options that differ between process 0 and the others. Started alone
// (no MPI launcher around it), povstream serve makes no MPI call at all.
#include <exception>
#include <memory>

#include "povstream/server/server.hpp"

namespace povstream::server::cluster {
class Job;
}

namespace povstream::cli {

class ServeJob {
 public:
  // Initialises MPI when a launcher started this process with others; adjusts `o` (o.job, and for the
  // processes other than 0: the endpoint they bind, no renders, no preview).
  explicit ServeJob(server::ServeOptions& o);
  ~ServeJob();  // waits for the other processes, then ends MPI
  // This process failed (`e` escapes serve: it cannot listen, a run failed). Alone it returns, and serve
  // says the error and exits as it always has. One of K processes: the others would wait for it in a
  // collective for ever, so it says the error here and ends the whole job (MPI_Abort with serve's exit
  // code: 2 for a usage error, else 1).
  void fail(const std::exception& e);
  ServeJob(const ServeJob&) = delete;
  ServeJob& operator=(const ServeJob&) = delete;

 private:
  std::unique_ptr<server::cluster::Job> job_;
  bool mpi_ = false;
};

// Whether a launcher (mpiexec, srun) started this process as one of several.
bool launched_as_mpi_job();

}  // namespace povstream::cli
