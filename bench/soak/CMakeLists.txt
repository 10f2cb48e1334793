# The load test (make soak, bench/soak/soak.sh; not run by ctest, which runs only its small self-test).
#   soak_driver   a solver-like MPI program streaming three kinds of payload every step
add_executable(soak_driver soak_driver.cpp)
target_link_libraries(soak_driver PRIVATE povstream::adaptor)

# The load test at a small scale passes, and its checker catches each kind of damage put into its output.
if(POVSTREAM_BUILD_TESTS)
  add_test(NAME bench.soak.checker COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/checker_test.sh ${CMAKE_BINARY_DIR})
  set_tests_properties(bench.soak.checker PROPERTIES TIMEOUT 300)
endif()
