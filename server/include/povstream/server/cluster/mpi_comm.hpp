#pragma once
// The Comm of K server processes over MPI. Only MPI's C API is used (no deprecated C++ bindings).
#ifndef OMPI_SKIP_MPICXX
#define OMPI_SKIP_MPICXX 1
#endif
#ifndef MPICH_SKIP_MPICXX
#define MPICH_SKIP_MPICXX 1
#endif
#include <mpi.h>

#include <memory>

#include "povstream/server/cluster/comm.hpp"

namespace povstream::server::cluster {

// A duplicate of `comm`: its messages never meet those of another Comm (each frame's writer has its own).
// Files are written with MPI-IO.
std::unique_ptr<Comm> make_mpi_comm(MPI_Comm comm);

}  // namespace povstream::server::cluster
