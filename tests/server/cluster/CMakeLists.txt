# The server as an MPI job of K processes: each test program runs under mpiexec with K = 1, 2 and 3, and
# every process runs every test (mpi_main.cpp), so that a test's collectives meet.
add_executable(cluster_test mpi_main.cpp comm_test.cpp)
target_link_libraries(cluster_test PRIVATE povstream::server povstream::server_internal povstream::test_support
                                           GTest::gtest)
foreach(k 1 2 3)
  povstream_add_mpi_test(server.cluster.k${k} ${k} $<TARGET_FILE:cluster_test>)
endforeach()

# The stages written by K processes against one process's output, byte for byte (stages_test.cpp).
add_executable(cluster_stages_test mpi_main.cpp stages_test.cpp)
target_link_libraries(cluster_stages_test PRIVATE povstream::server povstream::server_internal povstream::cell_mask
                                                  povstream::wire_layout povstream::test_support GTest::gtest)
foreach(k 1 2 3)
  povstream_add_mpi_test(server.cluster_stages.k${k} ${k} $<TARGET_FILE:cluster_stages_test>)
endforeach()
