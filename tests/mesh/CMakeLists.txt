# Tests of povstream::mesh: the case table, topology of random and hard fields, accuracy of vertices and
# normals, the mesh2 text read by the real POV-Ray, and `povstream mesh`.
# POVRAY_EXECUTABLE comes from tests/CMakeLists.txt.
add_executable(povstream_mesh_tests
  check.cpp
  topology_test.cpp
  hard_cases_test.cpp
  accuracy_test.cpp
  sdl_test.cpp
  cli_test.cpp
  simplify_test.cpp
  slab_test.cpp
)
target_link_libraries(povstream_mesh_tests PRIVATE povstream::mesh GTest::gtest_main)
add_dependencies(povstream_mesh_tests povstream)  # cli_test runs the real program
target_compile_definitions(povstream_mesh_tests PRIVATE
  POVRAY_EXECUTABLE="${POVRAY_EXECUTABLE}"
  POVSTREAM_EXE="$<TARGET_FILE:povstream>")
gtest_discover_tests(povstream_mesh_tests TEST_PREFIX "mesh." DISCOVERY_TIMEOUT 30)
