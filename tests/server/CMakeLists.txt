add_executable(server_test wire_client.cpp frame_assembler_test.cpp server_test.cpp ingest_test.cpp
                           pipeline_test.cpp frame_layout_test.cpp cellfield_stage_test.cpp)
target_link_libraries(server_test PRIVATE povstream::server povstream::proto povstream::cell_mask cppzmq GTest::gtest_main)
target_compile_definitions(server_test PRIVATE POVRAY_EXECUTABLE="${POVRAY_EXECUTABLE}")
gtest_discover_tests(server_test DISCOVERY_TIMEOUT 30)
# `povstream cells` on a raw voxel file: usage and file errors, and its includes rendered by POV-Ray.
add_test(NAME server.cells_cli
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cells_cli.sh $<TARGET_FILE:povstream> ${POVRAY_EXECUTABLE})
