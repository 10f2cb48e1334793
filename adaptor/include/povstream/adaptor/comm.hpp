#pragma once
// The adaptor talks to its communicator through this small interface, so most of the adaptor (and its
// tests) run without MPI; MpiComm is the real one.
#include <memory>
#include <string>

/* Only MPI's C API is used: keep the deprecated C++ bindings (and their link dependency) out. */
#ifndef OMPI_SKIP_MPICXX
#define OMPI_SKIP_MPICXX 1
#endif
#ifndef MPICH_SKIP_MPICXX
#define MPICH_SKIP_MPICXX 1
#endif
#include <mpi.h>

namespace povstream::adaptor {

class Comm {
 public:
  virtual ~Comm() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  // Collective: after the call every rank holds root's `data`.
  virtual void broadcast(std::string& data, int root) = 0;
};

// One process, no MPI calls at all.
class SerialComm final : public Comm {
 public:
  int rank() const override { return 0; }
  int size() const override { return 1; }
  void broadcast(std::string&, int) override {}
};

// Duplicates `comm` so the adaptor's collectives never interfere with the solver's messages.
std::unique_ptr<Comm> make_mpi_comm(MPI_Comm comm);

}  // namespace povstream::adaptor
