#include "povstream/adaptor/comm.hpp"

#include <climits>
#include <stdexcept>

namespace povstream::adaptor {
namespace {

class MpiComm final : public Comm {
 public:
  explicit MpiComm(MPI_Comm comm) {
    MPI_Comm_dup(comm, &comm_);
    MPI_Comm_rank(comm_, &rank_);
    MPI_Comm_size(comm_, &size_);
  }
  ~MpiComm() override {
    int finalized = 0;
    MPI_Finalized(&finalized);
    if (!finalized) MPI_Comm_free(&comm_);
  }
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  void broadcast(std::string& data, int root) override {
    unsigned long long n = data.size();
    MPI_Bcast(&n, 1, MPI_UNSIGNED_LONG_LONG, root, comm_);
    if (n > static_cast<unsigned long long>(INT_MAX)) throw std::length_error("broadcast larger than 2 GiB");
    data.resize(n);
    if (n) MPI_Bcast(data.data(), static_cast<int>(n), MPI_CHAR, root, comm_);
  }

 private:
  MPI_Comm comm_ = MPI_COMM_NULL;
  int rank_ = 0, size_ = 1;
};

}  // namespace

std::unique_ptr<Comm> make_mpi_comm(MPI_Comm comm) {
  return std::make_unique<MpiComm>(comm);
}

}  // namespace povstream::adaptor
