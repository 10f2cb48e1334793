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
  cellfield_test.cpp
  freesurface_test.cpp
  curve_keys_test.cpp
  vectorfield_test.cpp
)
target_link_libraries(povstream_config_tests PRIVATE povstream::config GTest::gtest_main)
target_compile_definitions(povstream_config_tests PRIVATE
  POVSTREAM_SHARED_DIR="${POVSTREAM_SHARED_DIR}"
  POVSTREAM_CONFIG_FIXTURES="${CMAKE_CURRENT_SOURCE_DIR}/fixtures")
gtest_discover_tests(povstream_config_tests TEST_PREFIX "config." DISCOVERY_TIMEOUT 30)

# The command lines that check parameter files, run as a user would (only when those programs are built).
if(TARGET povstream)
  add_test(NAME config.check_cli
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_cli.sh $<TARGET_FILE:povstream>
                   ${CMAKE_CURRENT_SOURCE_DIR}/fixtures)
endif()
if(TARGET lbm-mini)
  add_test(NAME config.lbm_check
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lbm_check.sh $<TARGET_FILE:lbm-mini>
                   ${CMAKE_CURRENT_SOURCE_DIR}/fixtures)
endif()
