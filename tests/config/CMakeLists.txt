# Tests of povstream::config. They read the seed listings from POVSTREAM_SHARED_DIR (set in
# tests/CMakeLists.txt), passed in as a compile definition of the same name.
add_executable(povstream_config_tests
  parameter_file_test.cpp
  expression_test.cpp
  povray_config_test.cpp
  listings_test.cpp
  describe_test.cpp
  robustness_test.cpp
)
target_link_libraries(povstream_config_tests PRIVATE povstream::config GTest::gtest_main)
target_compile_definitions(povstream_config_tests PRIVATE POVSTREAM_SHARED_DIR="${POVSTREAM_SHARED_DIR}")
gtest_discover_tests(povstream_config_tests TEST_PREFIX "config." DISCOVERY_TIMEOUT 30)
