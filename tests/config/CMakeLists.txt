# Tests of povstream::config. The project's own parameter files are in fixtures/ and always tested;
# the conformance tests against the report's listings read POVSTREAM_SHARED_DIR/seed/listings (set in
# tests/CMakeLists.txt) and are skipped when that directory does not exist.
add_executable(povstream_config_tests
  parameter_file_test.cpp
  expression_test.cpp
  povray_config_test.cpp
  robustness_test.cpp
  resources_test.cpp
  fixtures_test.cpp
  describe_test.cpp
  listings_test.cpp
)
target_link_libraries(povstream_config_tests PRIVATE povstream::config GTest::gtest_main)
target_compile_definitions(povstream_config_tests PRIVATE
  POVSTREAM_SHARED_DIR="${POVSTREAM_SHARED_DIR}"
  POVSTREAM_CONFIG_FIXTURES="${CMAKE_CURRENT_SOURCE_DIR}/fixtures")
gtest_discover_tests(povstream_config_tests TEST_PREFIX "config." DISCOVERY_TIMEOUT 30)
