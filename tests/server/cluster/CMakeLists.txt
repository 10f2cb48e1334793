# The server as an MPI job of K processes: each test program runs under mpiexec with K = 1, 2 and 3, and
# every process runs every test (mpi_main.cpp), so that a test's collectives meet.
add_executable(cluster_test mpi_main.cpp comm_test.cpp)
target_link_libraries(cluster_test PRIVATE povstream::server povstream::server_internal povstream::test_support
                                           GTest::gtest)
foreach(k 1 2 3)
  povstream_add_mpi_test(server.cluster.k${k} ${k} $<TARGET_FILE:cluster_test>)
endforeach()

# The FreeSurface stage with K processes: the include is byte for byte one process's, and closed. Frames are
# encoded by the adaptor's band encoder (../surface_frames.hpp); the mesh checker is tests/mesh's.
add_executable(cluster_surface_test mpi_main.cpp surface_test.cpp ${PROJECT_SOURCE_DIR}/tests/mesh/check.cpp)
target_include_directories(cluster_surface_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/.. ${PROJECT_SOURCE_DIR}/tests/mesh)
target_link_libraries(cluster_surface_test PRIVATE povstream::server povstream::server_internal povstream::adaptor
                                                   povstream::adaptor_internal povstream::mesh povstream::proto
                                                   povstream::cell_mask povstream::test_support GTest::gtest)
foreach(k 1 2 3)
  povstream_add_mpi_test(server.cluster_surface.k${k} ${k} $<TARGET_FILE:cluster_surface_test>)
endforeach()

# The stages written by K processes against one process's output, byte for byte (stages_test.cpp).
add_executable(cluster_stages_test mpi_main.cpp stages_test.cpp)
target_link_libraries(cluster_stages_test PRIVATE povstream::server povstream::server_internal povstream::cell_mask
                                                  povstream::wire_layout povstream::test_support GTest::gtest)
foreach(k 1 2 3)
  povstream_add_mpi_test(server.cluster_stages.k${k} ${k} $<TARGET_FILE:cluster_stages_test>)
endforeach()
