add_executable(server_test frame_assembler_test.cpp server_test.cpp)
target_link_libraries(server_test PRIVATE povstream::server povstream::adaptor povstream::proto cppzmq spdlog::spdlog GTest::gtest_main)
gtest_discover_tests(server_test DISCOVERY_TIMEOUT 30)
