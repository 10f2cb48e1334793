# povstream::test_support — what the tests share (namespace povstream::test, headers in
# include/povstream/test/): a temporary directory, a recording fake server (a ROUTER on loopback), pieces of
# hand-made wire messages, reading files, bounded waits. Built for the tests only, never installed.
# faultfs.c, fork_ranks.cpp, socket_comm.hpp and output_reader.py beside it are used by tests/e2e directly.
add_library(povstream_test_support STATIC
  src/fake_server.cpp
  src/files.cpp
  src/temp_dir.cpp
  src/wire_messages.cpp)
add_library(povstream::test_support ALIAS povstream_test_support)
target_include_directories(povstream_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(povstream_test_support PUBLIC povstream::proto povstream::cell_mask cppzmq Threads::Threads)
