#include "povstream/server/cluster/mpi_comm.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <climits>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "povstream/server/manifest.hpp"

namespace povstream::server::cluster {
namespace {

int checked_int(std::size_t n, const char* what) {
  if (n > static_cast<std::size_t>(INT_MAX))
    throw std::length_error(std::string(what) + ": more than 2 GiB between two server processes");
  return static_cast<int>(n);
}

std::string mpi_error(int code) {
  char text[MPI_MAX_ERROR_STRING];
  int len = 0;
  MPI_Error_string(code, text, &len);
  return std::string(text, static_cast<std::size_t>(len));
}

class MpiComm final : public Comm {
 public:
  explicit MpiComm(MPI_Comm comm) {
    MPI_Comm_dup(comm, &comm_);
    MPI_Comm_rank(comm_, &rank_);
    MPI_Comm_size(comm_, &size_);
    // File errors come back as codes (MPI-IO's default handler returns), and are turned into exceptions.
  }
  ~MpiComm() override {
    int finalized = 0;
    MPI_Finalized(&finalized);
    if (!finalized) MPI_Comm_free(&comm_);
  }
  int rank() const override { return rank_; }
  int size() const override { return size_; }

  std::vector<Bytes> allgather(const Bytes& mine) override {
    std::vector<int> counts(size_), displs(size_);
    const int n = checked_int(mine.size(), "allgather");
    MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, comm_);
    sent_ += static_cast<std::uint64_t>(n) * static_cast<std::uint64_t>(size_ - 1);
    Bytes all(total(counts, displs));
    MPI_Allgatherv(mine.data(), n, MPI_BYTE, all.data(), counts.data(), displs.data(), MPI_BYTE, comm_);
    return split(all, counts, displs);
  }

  std::vector<Bytes> gather(const Bytes& mine, int root) override {
    std::vector<int> counts(size_), displs(size_);
    const int n = checked_int(mine.size(), "gather");
    MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, root, comm_);
    if (rank_ != root) sent_ += static_cast<std::uint64_t>(n);
    Bytes all;
    if (rank_ == root) all.resize(total(counts, displs));
    MPI_Gatherv(mine.data(), n, MPI_BYTE, all.data(), counts.data(), displs.data(), MPI_BYTE, root, comm_);
    if (rank_ != root) return {};
    return split(all, counts, displs);
  }

  std::vector<Bytes> alltoall(const std::vector<Bytes>& to) override {
    if (static_cast<int>(to.size()) != size_)
      throw std::invalid_argument("alltoall: " + std::to_string(to.size()) + " parts for " +
                                  std::to_string(size_) + " processes");
    std::vector<int> scounts(size_), sdispls(size_), rcounts(size_), rdispls(size_);
    for (int q = 0; q < size_; ++q) {
      scounts[q] = checked_int(to[q].size(), "alltoall");
      if (q != rank_) sent_ += to[q].size();
    }
    Bytes out(total(scounts, sdispls));
    for (int q = 0; q < size_; ++q) std::copy(to[q].begin(), to[q].end(), out.begin() + sdispls[q]);
    MPI_Alltoall(scounts.data(), 1, MPI_INT, rcounts.data(), 1, MPI_INT, comm_);
    Bytes in(total(rcounts, rdispls));
    MPI_Alltoallv(out.data(), scounts.data(), sdispls.data(), MPI_BYTE, in.data(), rcounts.data(),
                  rdispls.data(), MPI_BYTE, comm_);
    return split(in, rcounts, rdispls);
  }

  Bytes broadcast(const Bytes& mine, int root) override {
    unsigned long long n = mine.size();
    MPI_Bcast(&n, 1, MPI_UNSIGNED_LONG_LONG, root, comm_);
    if (rank_ == root) sent_ += static_cast<std::uint64_t>(n) * static_cast<std::uint64_t>(size_ - 1);
    Bytes out = rank_ == root ? mine : Bytes(n);
    if (n) MPI_Bcast(out.data(), checked_int(n, "broadcast"), MPI_BYTE, root, comm_);
    return out;
  }

  std::int64_t sum(std::int64_t v) override {
    long long in = v, out = 0;
    MPI_Allreduce(&in, &out, 1, MPI_LONG_LONG, MPI_SUM, comm_);
    return out;
  }

  std::int64_t exscan_sum(std::int64_t v) override {
    long long in = v, out = 0;
    MPI_Exscan(&in, &out, 1, MPI_LONG_LONG, MPI_SUM, comm_);
    return rank_ == 0 ? 0 : out;  // MPI leaves process 0's result undefined
  }

  bool all(bool v) override {
    int in = v ? 1 : 0, out = 0;
    MPI_Allreduce(&in, &out, 1, MPI_INT, MPI_LAND, comm_);
    return out != 0;
  }

  std::uint32_t write_file(const std::string& path, std::uint64_t size,
                           const std::vector<FilePiece>& pieces) override {
    namespace fs = std::filesystem;
    // The temporary name is process 0's, so that every process opens the same file.
    std::string temp;
    std::string error;
    if (rank_ == 0) {
      std::error_code ec;
      fs::create_directories(fs::path(path).parent_path(), ec);
      // Of one length whatever the pid, so that the bytes exchanged per frame are the same in every run.
      char pid[16];
      std::snprintf(pid, sizeof pid, "%010d", static_cast<int>(::getpid()));
      temp = path + ".part" + pid;
    }
    const Bytes name = broadcast(Bytes(temp.begin(), temp.end()), 0);
    temp.assign(name.begin(), name.end());
    MPI_File fh = MPI_FILE_NULL;
    int rc = MPI_File_open(comm_, temp.c_str(), MPI_MODE_CREATE | MPI_MODE_WRONLY, MPI_INFO_NULL, &fh);
    if (rc != MPI_SUCCESS) error = "cannot create " + temp + ": " + mpi_error(rc);
    if (error.empty()) {
      rc = MPI_File_set_size(fh, static_cast<MPI_Offset>(size));  // collective; also truncates
      if (rc != MPI_SUCCESS) error = "cannot size " + temp + ": " + mpi_error(rc);
    }
    for (const FilePiece& p : pieces)
      if (error.empty() && p.offset + p.size > size)
        error = path + ": a piece of " + std::to_string(p.size) + " bytes at " + std::to_string(p.offset) +
                " lies beyond the file's " + std::to_string(size);
    // Every process takes part in the writes below, with nothing to write when it failed.
    const std::vector<FilePiece> none;
    const std::vector<FilePiece>& mine = error.empty() && fh != MPI_FILE_NULL ? pieces : none;
    std::size_t total = 0;
    for (const FilePiece& p : mine) total += p.size;
    if (fh != MPI_FILE_NULL) {
      const std::string why = all(total <= static_cast<std::size_t>(INT_MAX)) ? write_together(fh, mine)
                                                                             : write_one_by_one(fh, mine);
      if (error.empty() && !why.empty()) error = "cannot write " + temp + ": " + why;
    }
    if (fh != MPI_FILE_NULL) MPI_File_close(&fh);  // collective: every process's pieces are in after it
    bool ok = all(error.empty());
    std::uint32_t crc = 0;
    if (ok) ok = checksum(temp, size, crc, error);
    if (ok && rank_ == 0) {
      std::error_code ec;
      fs::rename(temp, path, ec);
      if (ec) error = "cannot rename " + temp + " to " + path + ": " + ec.message();
    }
    if (!all(error.empty())) {
      if (rank_ == 0) {
        std::error_code ec;
        fs::remove(temp, ec);
      }
      throw std::runtime_error(error.empty() ? path + ": another server process could not write its part"
                                             : error);
    }
    return crc;
  }

  std::uint64_t bytes_sent() const override { return sent_.load(); }
  std::uint64_t bytes_written() const override { return written_.load(); }

  // Collective, once the file is whole: each process reads back its K-th of it (in parallel, from the
  // page cache it was just written through) for that part's CRC-32, and the parts' CRCs are joined in
  // file order, on every process. False (and `error`) on every process when any could not read.
  bool checksum(const std::string& file, std::uint64_t size, std::uint32_t& crc, std::string& error) {
    const std::uint64_t from = size * static_cast<std::uint64_t>(rank_) / static_cast<std::uint64_t>(size_),
                        to = size * static_cast<std::uint64_t>(rank_ + 1) / static_cast<std::uint64_t>(size_);
    Bytes mine(1 + sizeof(std::uint32_t), 0);
    try {
      const std::uint32_t part = file_crc32(file, from, to - from);
      mine[0] = 1;
      std::memcpy(mine.data() + 1, &part, sizeof part);
    } catch (const std::exception& e) {
      error = e.what();
    }
    const std::vector<Bytes> parts = allgather(mine);
    crc = 0;  // the CRC-32 of no bytes
    for (int p = 0; p < size_; ++p) {
      const Bytes& b = parts[static_cast<std::size_t>(p)];
      if (b.size() != mine.size() || b[0] != 1) return false;
      std::uint32_t part = 0;
      std::memcpy(&part, b.data() + 1, sizeof part);
      const std::uint64_t lo = size * static_cast<std::uint64_t>(p) / static_cast<std::uint64_t>(size_),
                          hi = size * static_cast<std::uint64_t>(p + 1) / static_cast<std::uint64_t>(size_);
      crc = crc32_join(crc, part, hi - lo);
    }
    return true;
  }

  // One collective write: the pieces in file order, adjacent ones joined, packed into one buffer and
  // written through a view of exactly their extents, so that MPI-IO's collective buffering turns the many
  // short rows of a share's patches into few large writes.
  std::string write_together(MPI_File fh, const std::vector<FilePiece>& pieces) {
    std::vector<const FilePiece*> order;
    for (const FilePiece& p : pieces)
      if (p.size) order.push_back(&p);
    std::sort(order.begin(), order.end(), [](const FilePiece* a, const FilePiece* b) { return a->offset < b->offset; });
    std::vector<MPI_Aint> at;
    std::vector<int> len;
    Bytes packed;
    for (const FilePiece* p : order) {
      if (!at.empty() && static_cast<std::uint64_t>(at.back()) + static_cast<std::uint64_t>(len.back()) == p->offset)
        len.back() += static_cast<int>(p->size);
      else {
        at.push_back(static_cast<MPI_Aint>(p->offset));
        len.push_back(static_cast<int>(p->size));
      }
      const auto* d = static_cast<const std::uint8_t*>(p->data);
      packed.insert(packed.end(), d, d + p->size);
    }
    MPI_Datatype view;
    MPI_Type_create_hindexed(static_cast<int>(at.size()), len.data(), at.data(), MPI_BYTE, &view);
    MPI_Type_commit(&view);
    int rc = MPI_File_set_view(fh, 0, MPI_BYTE, view, "native", MPI_INFO_NULL);
    MPI_Status st;
    if (rc == MPI_SUCCESS)
      rc = MPI_File_write_all(fh, packed.data(), static_cast<int>(packed.size()), MPI_BYTE, &st);
    MPI_Type_free(&view);
    if (rc != MPI_SUCCESS) return mpi_error(rc);
    written_ += packed.size();
    return "";
  }
  // The same, piece by piece (more than 2 GiB from one process: beyond one call's count).
  std::string write_one_by_one(MPI_File fh, const std::vector<FilePiece>& pieces) {
    for (const FilePiece& p : pieces)
      for (std::size_t done = 0; done < p.size;) {
        const int n = static_cast<int>(std::min<std::size_t>(p.size - done, 1 << 30));
        MPI_Status st;
        const int rc = MPI_File_write_at(fh, static_cast<MPI_Offset>(p.offset + done),
                                         static_cast<const char*>(p.data) + done, n, MPI_BYTE, &st);
        if (rc != MPI_SUCCESS) return mpi_error(rc);
        done += static_cast<std::size_t>(n);
        written_ += static_cast<std::uint64_t>(n);
      }
    return "";
  }

 private:
  static std::size_t total(const std::vector<int>& counts, std::vector<int>& displs) {
    std::size_t at = 0;
    for (std::size_t i = 0; i < counts.size(); ++i) {
      displs[i] = checked_int(at, "exchange");
      at += static_cast<std::size_t>(counts[i]);
    }
    checked_int(at, "exchange");
    return at;
  }
  static std::vector<Bytes> split(const Bytes& all, const std::vector<int>& counts,
                                  const std::vector<int>& displs) {
    std::vector<Bytes> out(counts.size());
    for (std::size_t i = 0; i < counts.size(); ++i)
      out[i].assign(all.begin() + displs[i], all.begin() + displs[i] + counts[i]);
    return out;
  }

  MPI_Comm comm_ = MPI_COMM_NULL;
  int rank_ = 0, size_ = 1;
  std::atomic<std::uint64_t> sent_{0}, written_{0};
};

}  // namespace

std::unique_ptr<Comm> make_mpi_comm(MPI_Comm comm) {
  return std::make_unique<MpiComm>(comm);
}

}  // namespace povstream::server::cluster
