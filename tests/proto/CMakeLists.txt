# The CellField mask codec, as both the adaptor and the server use it.
add_executable(cell_mask_test cell_mask_test.cpp)
target_link_libraries(cell_mask_test PRIVATE povstream::cell_mask GTest::gtest_main)
gtest_discover_tests(cell_mask_test DISCOVERY_TIMEOUT 30)

# The object record's rules, as both the adaptor (objects) and the server (records) apply them.
add_executable(object_record_test object_record_test.cpp)
target_link_libraries(object_record_test PRIVATE povstream::cell_mask GTest::gtest_main)
gtest_discover_tests(object_record_test DISCOVERY_TIMEOUT 30)
