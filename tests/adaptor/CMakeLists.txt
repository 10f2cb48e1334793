# The adaptor through its public API against a recording FakeServer (or none, or a TCP service that is not
# povstream), without MPI (SerialComm) but for the C API's communicator; one file per concern.
add_executable(adaptor_test
  adaptor_support.cpp
  open_test.cpp
  vectorfield_test.cpp
  densfield_test.cpp
  close_warnings_test.cpp
  queue_test.cpp
  cellfield_test.cpp
  flag_names_test.cpp
  objects_test.cpp
  resync_test.cpp
  redirect_test.cpp)
target_link_libraries(adaptor_test PRIVATE povstream::adaptor povstream::proto povstream::cell_mask povstream::test_support
                                           cppzmq GTest::gtest_main)
gtest_discover_tests(adaptor_test DISCOVERY_TIMEOUT 30)

# put_fill_levels against a real ROUTER, and its band encoder through its own header.
add_executable(adaptor_surface_test surface_test.cpp)
target_link_libraries(adaptor_surface_test PRIVATE povstream::adaptor povstream::adaptor_internal povstream::config
                                                   povstream::proto povstream::cell_mask povstream::test_support
                                                   GTest::gtest_main)
gtest_discover_tests(adaptor_surface_test DISCOVERY_TIMEOUT 30)

# Internals of the adaptor (extraction, the sender's pool and courier), tested through their own headers.
add_executable(adaptor_internals_test extract_test.cpp sender_test.cpp delivery_test.cpp route_test.cpp)
target_link_libraries(adaptor_internals_test PRIVATE povstream::adaptor povstream::adaptor_internal povstream::config
                                                     povstream::proto cppzmq GTest::gtest_main)
gtest_discover_tests(adaptor_internals_test DISCOVERY_TIMEOUT 30)
# The same extraction with ordinary stores (the benchmarks' comparison mode) must give the same bytes.
gtest_discover_tests(adaptor_internals_test DISCOVERY_TIMEOUT 30 TEST_FILTER "Extract.*" TEST_PREFIX "plain_stores."
                     PROPERTIES ENVIRONMENT POVSTREAM_ADAPTOR_STORES=plain)

# The C API from C, serial and under mpiexec, with nobody listening (port 9: discard, nothing bound).
add_executable(c_api_smoke c_api_smoke.c)
target_link_libraries(c_api_smoke PRIVATE povstream::adaptor MPI::MPI_C)
set_target_properties(c_api_smoke PROPERTIES LINKER_LANGUAGE CXX)
add_test(NAME adaptor.c_api.serial COMMAND $<TARGET_FILE:c_api_smoke> ${CMAKE_CURRENT_SOURCE_DIR}/c_api_smoke.prm tcp://127.0.0.1:9)
povstream_add_mpi_test(adaptor.c_api.mpi4 4 $<TARGET_FILE:c_api_smoke> ${CMAKE_CURRENT_SOURCE_DIR}/c_api_smoke.prm tcp://127.0.0.1:9)

# CURVE keys of the adaptor: open's errors, and a real CURVE server that admits one key and refuses another.
add_executable(adaptor_security_test security_test.cpp)
target_link_libraries(adaptor_security_test PRIVATE povstream::adaptor povstream::server povstream::config
                                                    povstream::test_support GTest::gtest_main)
gtest_discover_tests(adaptor_security_test DISCOVERY_TIMEOUT 30)
