add_executable(server_test wire_client.cpp frame_assembler_test.cpp server_test.cpp ingest_test.cpp
                           pipeline_test.cpp frame_layout_test.cpp cellfield_stage_test.cpp)
target_link_libraries(server_test PRIVATE povstream::server povstream::adaptor povstream::proto povstream::cell_mask cppzmq
                                          spdlog::spdlog povstream::test_support GTest::gtest_main)
target_compile_definitions(server_test PRIVATE POVRAY_EXECUTABLE="${POVRAY_EXECUTABLE}")
gtest_discover_tests(server_test DISCOVERY_TIMEOUT 30)

# A standing server: run directories, the manifest, many runs at once and after each other, restarts.
find_package(ZLIB REQUIRED)  # the test checks the manifest against zlib itself
add_executable(runs_test wire_client.cpp run_dir_test.cpp manifest_test.cpp runs_test.cpp server_parts_test.cpp)
target_link_libraries(runs_test PRIVATE povstream::server povstream::server_internal povstream::proto cppzmq
                                        spdlog::spdlog ZLIB::ZLIB povstream::test_support GTest::gtest_main)
gtest_discover_tests(runs_test DISCOVERY_TIMEOUT 30)

# Ingest of CellField masks, on the server's own Ingest class (its header is internal).
add_executable(cellfield_ingest_test cellfield_ingest_test.cpp)
target_link_libraries(cellfield_ingest_test PRIVATE povstream::server povstream::server_internal povstream::proto
                                                    povstream::cell_mask cppzmq povstream::test_support
                                                    GTest::gtest_main)
gtest_discover_tests(cellfield_ingest_test DISCOVERY_TIMEOUT 30)

# Where POV-Ray puts interpolated DensField values (real server, real povray): its own program, so that
# its cases show up on their own.
add_executable(interpolation_test wire_client.cpp interpolation_test.cpp densfield_halo_test.cpp)
target_link_libraries(interpolation_test PRIVATE povstream::server povstream::proto cppzmq povstream::test_support
                                                 GTest::gtest_main)
target_compile_definitions(interpolation_test PRIVATE POVRAY_EXECUTABLE="${POVRAY_EXECUTABLE}"
  ISOSURFACE_INC="${PROJECT_SOURCE_DIR}/solver-mini/cases/Isosurface.inc")
gtest_discover_tests(interpolation_test DISCOVERY_TIMEOUT 30)
# `povstream cells` on a raw voxel file: usage and file errors, and its includes rendered by POV-Ray.
add_test(NAME server.cells_cli
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cells_cli.sh $<TARGET_FILE:povstream> ${POVRAY_EXECUTABLE})

# The Objects stage: ids across ranks and over the whole uint64 range (from the real adaptor), history in
# frame order, hard records (real pipeline, real server, real POV-Ray).
add_executable(objects_server_test wire_client.cpp objects_stage_test.cpp)
target_link_libraries(objects_server_test PRIVATE povstream::server povstream::server_internal povstream::adaptor
                                                  povstream::proto povstream::cell_mask cppzmq povstream::test_support
                                                  GTest::gtest_main)
target_compile_definitions(objects_server_test PRIVATE POVRAY_EXECUTABLE="${POVRAY_EXECUTABLE}")
gtest_discover_tests(objects_server_test DISCOVERY_TIMEOUT 30)
# The free surface: band == dense, 1/2/4/8 ranks through the real server, `povstream mesh` against the
# server, and the real POV-Ray on Listings 11-12 (fixtures/). It encodes with the adaptor's band encoder.
add_executable(surface_stage_test wire_client.cpp surface_stage_test.cpp surface_backpressure_test.cpp)
target_link_libraries(surface_stage_test PRIVATE povstream::server povstream::adaptor povstream::adaptor_internal
                                                 povstream::config povstream::mesh povstream::proto povstream::cell_mask
                                                 cppzmq povstream::test_support GTest::gtest_main)
target_compile_definitions(surface_stage_test PRIVATE POVRAY_EXECUTABLE="${POVRAY_EXECUTABLE}"
  POVSTREAM_EXE="$<TARGET_FILE:povstream>" SURFACE_FIXTURES="${CMAKE_CURRENT_SOURCE_DIR}/fixtures")
add_dependencies(surface_stage_test povstream)
gtest_discover_tests(surface_stage_test DISCOVERY_TIMEOUT 30)
# The preview lane (--preview DIR): real POV-Ray renders, the files and the page it writes.
add_executable(preview_test preview_test.cpp)
target_link_libraries(preview_test PRIVATE povstream::server povstream::server_internal  # render_backend.hpp
                                           povstream::test_support GTest::gtest_main)
gtest_discover_tests(preview_test DISCOVERY_TIMEOUT 30)
# A rank that dies or stops sending, and a rank's Hello again, on the real Ingest with a fake clock.
add_executable(ingest_liveness_test ingest_liveness_test.cpp)
target_link_libraries(ingest_liveness_test PRIVATE povstream::server povstream::server_internal povstream::proto
                                                   povstream::cell_mask cppzmq povstream::test_support
                                                   GTest::gtest_main)
gtest_discover_tests(ingest_liveness_test DISCOVERY_TIMEOUT 30)

# Frames lost to a full or unwritable output: what is logged through an outage, and a pipeline that
# loses frames, goes on and writes again (a real directory made unwritable by the fault library).
add_executable(write_outage_test write_outage_test.cpp)
target_link_libraries(write_outage_test PRIVATE povstream::server spdlog::spdlog povstream::test_support
                                                GTest::gtest_main)
gtest_discover_tests(write_outage_test DISCOVERY_TIMEOUT 30)
# Hostile and broken input: decode.hpp's checks, the caps, and frames of NaN, infinities and absurd objects
# parsed by the real POV-Ray.
add_executable(hostile_test hostile_test.cpp)
target_link_libraries(hostile_test PRIVATE povstream::server povstream::server_internal povstream::proto
                                           povstream::cell_mask cppzmq povstream::test_support GTest::gtest_main)
target_compile_definitions(hostile_test PRIVATE POVRAY_EXECUTABLE="${POVRAY_EXECUTABLE}")
gtest_discover_tests(hostile_test DISCOVERY_TIMEOUT 30)
# The hostile client of tests/e2e/hostile_barrage.sh: malformed messages of every class over a real socket.
add_executable(povstream_hostile_client hostile_client.cpp)
target_link_libraries(povstream_hostile_client PRIVATE povstream::proto povstream::cell_mask cppzmq povstream::test_support)
# What the fuzz targets found in decoding and ingest (fuzz/), one test each.
add_executable(server_fuzz_findings_test fuzz_findings_test.cpp)
target_link_libraries(server_fuzz_findings_test PRIVATE povstream::server povstream::server_internal povstream::proto
                                                        povstream::cell_mask cppzmq GTest::gtest_main)
gtest_discover_tests(server_fuzz_findings_test DISCOVERY_TIMEOUT 30)

# CURVE: binds that need keys, key files, and a real server refusing unknown and plaintext clients.
add_executable(security_test security_test.cpp)
target_link_libraries(security_test PRIVATE povstream::server povstream::proto cppzmq GTest::gtest_main)
gtest_discover_tests(security_test DISCOVERY_TIMEOUT 30)
# The VectorField stage: one lattice from every rank, streamlines and glyphs as the real POV-Ray sees them.
add_executable(vectorfield_stage_test wire_client.cpp vectorfield_stage_test.cpp)
target_link_libraries(vectorfield_stage_test PRIVATE povstream::server povstream::proto cppzmq povstream::test_support
                                                     GTest::gtest_main)
target_compile_definitions(vectorfield_stage_test PRIVATE POVRAY_EXECUTABLE="${POVRAY_EXECUTABLE}")
gtest_discover_tests(vectorfield_stage_test DISCOVERY_TIMEOUT 30)

# The server as one MPI job of K processes (mpiexec -n K povstream serve).
add_subdirectory(cluster)
