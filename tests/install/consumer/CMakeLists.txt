# A solver outside the povstream tree, built against an installed povstream: the two lines a solver adds
# are find_package(povstream) and target_link_libraries(... povstream::adaptor). tests/install/run.sh
# configures it with CMAKE_PREFIX_PATH pointing at a fresh `cmake --install`.
cmake_minimum_required(VERSION 3.20)
project(povstream_consumer LANGUAGES C CXX)

find_package(povstream 0.1 REQUIRED)

add_executable(attach_c attach.c)        # the C API, as in the README
target_link_libraries(attach_c PRIVATE povstream::adaptor)
add_executable(attach_cxx attach.cpp)    # the C++ API, without MPI (SerialComm)
target_compile_features(attach_cxx PRIVATE cxx_std_17)
target_link_libraries(attach_cxx PRIVATE povstream::adaptor)
