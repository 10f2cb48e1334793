#pragma once
// An adaptor::Comm over Unix socket pairs, for ranks that are separate processes forked by one parent
// (fork_ranks): unlike MPI's launcher, nothing kills the other ranks when one of them dies. A star with
// rank 0 at its centre: the parent makes one socket pair per other rank before it forks, rank 0 keeps one
// end of every pair, rank r the other end of its own. broadcast() is all the adaptor needs (at open).
#include <sys/socket.h>
#include <unistd.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "povstream/adaptor/comm.hpp"

namespace povstream::test {

class SocketComm final : public adaptor::Comm {
 public:
  // Rank 0: `peers[r]` is its end of rank r's pair (peers[0] unused). Rank r > 0: `peers` = {its end}.
  SocketComm(int rank, int size, std::vector<int> peers) : rank_(rank), size_(size), fds_(std::move(peers)) {}
  ~SocketComm() override {
    for (int fd : fds_)
      if (fd >= 0) ::close(fd);
  }
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  void broadcast(std::string& data, int root) override {
    if (rank_ == 0) {
      if (root != 0) data = receive(fds_.at(root));
      for (int r = 1; r < size_; ++r)
        if (r != root) send(fds_[r], data);
    } else if (rank_ == root) {
      send(fds_.at(0), data);
    } else {
      data = receive(fds_.at(0));
    }
  }

 private:
  static void write_all(int fd, const char* p, std::size_t n) {
    while (n > 0) {
      const ssize_t k = ::write(fd, p, n);
      if (k <= 0) throw std::runtime_error("SocketComm: write failed (a rank died during open?)");
      p += k, n -= static_cast<std::size_t>(k);
    }
  }
  static void read_all(int fd, char* p, std::size_t n) {
    while (n > 0) {
      const ssize_t k = ::read(fd, p, n);
      if (k <= 0) throw std::runtime_error("SocketComm: read failed (a rank died during open?)");
      p += k, n -= static_cast<std::size_t>(k);
    }
  }
  static void send(int fd, const std::string& data) {
    const std::uint64_t n = data.size();
    write_all(fd, reinterpret_cast<const char*>(&n), sizeof n);
    write_all(fd, data.data(), data.size());
  }
  static std::string receive(int fd) {
    std::uint64_t n = 0;
    read_all(fd, reinterpret_cast<char*>(&n), sizeof n);
    std::string data(n, '\0');
    read_all(fd, data.data(), n);
    return data;
  }

  int rank_, size_;
  std::vector<int> fds_;
};

}  // namespace povstream::test
