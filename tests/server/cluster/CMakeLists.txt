# The server as an MPI job of K processes: each test program runs under mpiexec with K = 1, 2 and 3, and
# every process runs every test (mpi_main.cpp), so that a test's collectives meet.
add_executable(cluster_test mpi_main.cpp comm_test.cpp)
target_link_libraries(cluster_test PRIVATE povstream::server povstream::server_internal povstream::test_support
                                           GTest::gtest)
foreach(k 1 2 3)
  povstream_add_mpi_test(server.cluster.k${k} ${k} $<TARGET_FILE:cluster_test>)
endforeach()
