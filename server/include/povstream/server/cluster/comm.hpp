#pragma once
// The server processes of one `povstream serve` job (mpiexec -n K) talk to each other through this small
// interface, so every stage runs the same code for one process (SelfComm: no MPI call at all) and for K.
// Every call is collective: each process of the job makes the same calls in the same order. A frame's
// stages use the frame's Comm (CompleteFrame::processes()), which no other frame uses at the same time.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace povstream::server::cluster {

using Bytes = std::vector<std::uint8_t>;

// `size` bytes at `offset` of a shared file.
struct FilePiece {
  std::uint64_t offset = 0;
  const void* data = nullptr;
  std::size_t size = 0;
};

class Comm {
 public:
  virtual ~Comm() = default;
  virtual int rank() const = 0;  // this server process, 0..size()-1
  virtual int size() const = 0;  // server processes in the job
  // Every process's bytes, by process, on every process.
  virtual std::vector<Bytes> allgather(const Bytes& mine) = 0;
  // Every process's bytes, by process, on `root`; an empty vector on the others.
  virtual std::vector<Bytes> gather(const Bytes& mine, int root) = 0;
  // to[q] goes to process q (to.size() == size()); returns what each process sent this one, by process.
  virtual std::vector<Bytes> alltoall(const std::vector<Bytes>& to) = 0;
  // root's bytes on every process.
  virtual Bytes broadcast(const Bytes& mine, int root) = 0;
  virtual std::int64_t sum(std::int64_t v) = 0;         // over every process
  virtual std::int64_t exscan_sum(std::int64_t v) = 0;  // over the processes before this one (0 on 0)
  virtual bool all(bool v) = 0;                         // true on every process when it is on every one
  // Writes one file of `size` bytes at `path` together: every process its pieces (pieces of different
  // processes do not overlap; bytes no piece covers are 0). Atomic: written under a temporary name that
  // process 0 renames once every process's pieces are in. Returns the file's CRC-32 (zlib's), on every
  // process: each reads back its K-th of the file, so that no one process reads the whole of it for the
  // manifest. Throws std::runtime_error naming the file, on every process, when any process could not
  // write or read back.
  virtual std::uint32_t write_file(const std::string& path, std::uint64_t size,
                                   const std::vector<FilePiece>& pieces) = 0;
  // Bytes this process has sent to the others so far (the exchanges above; not the files), and written
  // into shared files: what the report's model of a K-process job is built from.
  virtual std::uint64_t bytes_sent() const { return 0; }
  virtual std::uint64_t bytes_written() const { return 0; }
};

// The whole job in this process: no MPI call at all.
class SelfComm final : public Comm {
 public:
  int rank() const override { return 0; }
  int size() const override { return 1; }
  std::vector<Bytes> allgather(const Bytes& mine) override { return {mine}; }
  std::vector<Bytes> gather(const Bytes& mine, int) override { return {mine}; }
  std::vector<Bytes> alltoall(const std::vector<Bytes>& to) override { return to; }
  Bytes broadcast(const Bytes& mine, int) override { return mine; }
  std::int64_t sum(std::int64_t v) override { return v; }
  std::int64_t exscan_sum(std::int64_t) override { return 0; }
  bool all(bool v) override { return v; }
  std::uint32_t write_file(const std::string& path, std::uint64_t size,
                           const std::vector<FilePiece>& pieces) override;
};

// Process 0's comm when nothing else is given: the frame is all in this process.
Comm& self();

// Which server process takes solver rank `rank` of `ranks` when the job has `processes`: contiguous
// shares (process p takes the ranks r with r * processes / ranks == p), so that each share is compact in
// space when the solver numbers its blocks in space order.
inline int share_of(int rank, int ranks, int processes) {
  if (ranks <= 0 || processes <= 1) return 0;
  return static_cast<int>(static_cast<std::int64_t>(rank) * processes / ranks);
}
// The first rank of process p's share (share_begin(p + 1, ...): one past its last).
inline int share_begin(int process, int ranks, int processes) {
  if (processes <= 1) return process <= 0 ? 0 : ranks;
  const std::int64_t n = static_cast<std::int64_t>(process) * ranks;
  return static_cast<int>((n + processes - 1) / processes);
}

}  // namespace povstream::server::cluster
