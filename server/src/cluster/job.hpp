#pragma once
// One server process's part in a K-process `povstream serve` job (mpiexec -n K): the control channel between
// the processes and the agreement on which frames are written.
//
// Each process gathers its share of every run's ranks and says, per frame, what it has: a part to write, an
// empty part (none of its ranks sent one whole), or that the frame is lost (a rank dropped it, ...).
// Process 0 (the leader) decides each frame, in frame order, once every process has said (a process that
// reported a later frame or whose ranks are done has nothing of it: frames close in order), and tells every
// process: write it (complete or not, how many ranks were heard) or not. Every process hands the frames
// decided to its run's pipeline in that one order, so their stages' collectives meet. A frame a process
// has not seen while the others have is asked for (Expect) so that its timeouts close it there too.
// Process 0 also tells the others about each run: its configuration, directory and Comm (RunStart), and
// when it is over (RunDone); and when the job stops (Stop).
//
// Threads: the ingest thread reports and takes events; a thread of the job's own moves the messages (MPI
// with MPI_THREAD_MULTIPLE: the frames' writers use their own Comms at the same time).
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "povstream/server/cluster/mpi_comm.hpp"
#include "povstream/server/frame.hpp"

namespace povstream::server::cluster {

// What a process has of a frame.
enum class Part : std::uint8_t { Written = 1, Empty = 2, Lost = 3 };

// What the ingest thread of each process does next (Job::take_events).
struct JobEvent {
  enum class Type { RunStart, Expect, RunDone, Stop } type = Type::RunStart;
  std::uint64_t run_id = 0;
  std::uint64_t frame = 0;  // Expect
  // RunStart: the run's ranks, directory (process 0's choice), whether it resumes, rank 0's Config header as
  // it came (serialised), and the Comm slot its frames are written over.
  std::uint32_t ranks = 0;
  std::string dir;
  bool resume = false;
  std::string config;
  int slot = 0;
};

// Where a run's decided frames go on this process (its pipeline), and whether its manifest has a frame.
struct RunSink {
  std::function<void(CompleteFrame)> enqueue;
  std::function<bool(std::uint64_t frame)> taken;  // process 0 only
  bool write_incomplete = true;                    // process 0's --incomplete
  // Process 0: false when the run's outputs could not be opened there (no manifest, no Globals.inc to
  // commit to): every frame is then decided not written, so no process enters a frame's collectives.
  bool writable = true;
};

class Job {
 public:
  // Collective over `world` (MPI initialised with MPI_THREAD_MULTIPLE). `slots`: runs written at once.
  Job(MPI_Comm world, int slots);
  ~Job();  // collective: stops the thread
  Job(const Job&) = delete;
  Job& operator=(const Job&) = delete;

  int process() const { return rank_; }
  int processes() const { return size_; }
  bool leader() const { return rank_ == 0; }
  // Collective, at startup: every process's endpoint, by process.
  std::vector<std::string> exchange_endpoints(const std::string& mine);

  // The ingest thread.
  // Process 0: a run's Config was accepted: the others learn the run (RunStart). Returns its Comm slot.
  int start_run(std::uint64_t run_id, std::uint32_t ranks, const std::string& dir, bool resume,
                const std::string& config);
  // This process's part of a frame (the frame itself when Written).
  void report(std::uint64_t run_id, std::uint64_t frame, std::int64_t step, Part part, bool complete = true,
              int ranks_heard = 0, std::optional<CompleteFrame> data = std::nullopt);
  // This process's ranks of the run are all done (Bye or gone): nothing more comes of them.
  void share_over(std::uint64_t run_id);
  std::vector<JobEvent> take_events();
  // Process 0: ends a run before its ranks are done (it was silent too long): the frames decided so far
  // are written everywhere, the others are not, and every process closes the run.
  void end_run(std::uint64_t run_id);
  // Process 0: stops the job (the runs' frames decided so far are written); the others then get Stop.
  void stop();
  // A process other than 0 was asked to stop (a signal): process 0 is asked to stop the job.
  void request_stop();
  bool stop_requested() const { return stop_requested_.load(); }

  // A run's pipeline on this process (frames decided before are handed to it now); detach: the run is done.
  void attach(std::uint64_t run_id, RunSink sink);
  void detach(std::uint64_t run_id);
  // Whether process 0 said the run is over (every process's share done, every frame decided).
  bool run_done(std::uint64_t run_id) const;
  // Whether every frame decided for the run has been handed to its pipeline and no more will be (the
  // run is done, or the job stops): its pipeline may close.
  bool settled(std::uint64_t run_id) const;
  Comm* comm(int slot) { return slots_.at(static_cast<std::size_t>(slot)).get(); }

 private:
  struct Outcome {
    Part part = Part::Empty;
    bool complete = true;
    int heard = 0;
    std::int64_t step = 0;
  };
  struct Decision {
    std::uint64_t frame = 0;
    std::int64_t step = 0;
    bool write = false, complete = true;
    int heard = 0;
  };
  // Process 0's view of a run.
  struct Table {
    std::uint32_t ranks = 0;
    std::map<std::uint64_t, std::map<int, Outcome>> frames;  // undecided, by frame, by process
    std::vector<std::optional<std::uint64_t>> newest;        // per process: newest frame reported
    std::vector<bool> over;                                  // per process: its share is done
    std::map<std::uint64_t, std::chrono::steady_clock::time_point> first_seen;
    std::map<std::uint64_t, bool> expected;  // Expect sent
    std::optional<std::uint64_t> decided;    // the newest frame decided
    bool started = false, done = false;
    int slot = -1;
  };
  // Every process's view of a run.
  struct Local {
    std::map<std::uint64_t, CompleteFrame> parked;  // reported Written, not decided yet
    std::vector<Decision> held;                     // decided before the sink came
    std::optional<RunSink> sink;
    std::uint32_t ranks = 0;
    int slot = -1;
    bool done = false;
  };

  void loop();
  void send(int to, int tag, Bytes bytes);
  void on_message(int from, int tag, const Bytes& bytes);  // under mutex_
  void leader_outcome(std::uint64_t run, int from, std::uint64_t frame, const Outcome& o);
  void leader_over(std::uint64_t run, int from);
  void decide(std::uint64_t run);  // process 0: every frame that can be decided now, in order
  void apply(std::uint64_t run, const Decision& d);
  void finish_run(std::uint64_t run);
  bool share_empty(const Table& t, int p) const;

  MPI_Comm control_ = MPI_COMM_NULL;
  int rank_ = 0, size_ = 1;
  std::vector<std::unique_ptr<Comm>> slots_;
  std::vector<bool> slot_used_;

  mutable std::mutex mutex_;
  std::condition_variable handed_;         // frames were handed to a pipeline (a parked one may be gone)
  std::map<std::uint64_t, Table> tables_;  // process 0
  std::map<std::uint64_t, Local> local_;
  std::vector<JobEvent> events_;
  std::vector<std::pair<int, std::pair<int, Bytes>>> outbox_;  // to, tag, bytes
  bool handing_ = false;  // the job's thread is handing frames to pipelines (outside mutex_)
  std::atomic<bool> stopping_{false}, stop_requested_{false}, quit_{false};
  std::thread thread_;
};

}  // namespace povstream::server::cluster
