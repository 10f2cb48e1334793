// GoogleTest under mpiexec: every server process of the job runs every test, so that the collectives of
// a test meet; a failure on any process fails the job. Only process 0 prints its results in full.
#include <gtest/gtest.h>

#include "povstream/server/cluster/mpi_comm.hpp"

int main(int argc, char** argv) {
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_MULTIPLE, &provided);
  ::testing::InitGoogleTest(&argc, argv);
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  if (rank != 0) {
    auto& listeners = ::testing::UnitTest::GetInstance()->listeners();
    delete listeners.Release(listeners.default_result_printer());
  }
  const int failed = RUN_ALL_TESTS();
  int any = 0;
  MPI_Allreduce(&failed, &any, 1, MPI_INT, MPI_LOR, MPI_COMM_WORLD);
  if (any && rank == 0 && !failed) std::fprintf(stderr, "another server process failed a test\n");
  MPI_Finalize();
  return any ? 1 : 0;
}
