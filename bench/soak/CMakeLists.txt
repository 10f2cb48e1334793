# The load test (make soak, bench/soak/soak.sh): not part of ctest.
#   soak_driver   a solver-like MPI program streaming three kinds of payload every step
add_executable(soak_driver soak_driver.cpp)
target_link_libraries(soak_driver PRIVATE povstream::adaptor)
