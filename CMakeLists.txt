cmake_minimum_required(VERSION 3.20)
project(povstream VERSION 0.1.0 LANGUAGES C CXX)

# povstream: in-transit POV-Ray visualization for block-structured fluid solvers.
# One library target per folder, exported as povstream::<folder>; dependencies point one way:
#   solver-mini -> adaptor -> {proto, config}      server -> scene -> config, server -> {proto, mesh}

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)

option(POVSTREAM_BUILD_TESTS "Build the tests" ON)
option(POVSTREAM_BUILD_BENCH "Build the benchmarks" ON)
# Compute nodes need only what a solver links: the adaptor (with config and proto) and its package.
# Nothing of the server side is looked for (spdlog, CLI11, POV-Ray, FFmpeg), nor GoogleTest or Benchmark.
option(POVSTREAM_ADAPTOR_ONLY "Build only the adaptor library and its find_package(povstream) package" OFF)
# The Fortran module over the C API (adaptor/fortran) is built and installed when a Fortran compiler exists.
# libFuzzer targets (fuzz/) in a tree of their own, configured with clang (`make fuzz`): only what they
# fuzz is built (config, proto, the server's decoding and ingest), instrumented for coverage and sanitizers.
option(POVSTREAM_FUZZ "Build only the libFuzzer targets of fuzz/ (needs clang)" OFF)
if(POVSTREAM_FUZZ)
  set(POVSTREAM_FORTRAN OFF)
endif()
option(POVSTREAM_FORTRAN "Build the Fortran module povstream if a Fortran compiler is found" ON)
if(POVSTREAM_FORTRAN)
  include(CheckLanguage)
  check_language(Fortran)
  if(CMAKE_Fortran_COMPILER)
    enable_language(Fortran)
  else()
    message(STATUS "povstream: no Fortran compiler found: the Fortran module is not built")
  endif()
endif()

find_package(Threads REQUIRED)
find_package(cppzmq REQUIRED)
find_package(Protobuf REQUIRED)
if(POVSTREAM_FUZZ)
  find_package(spdlog REQUIRED)
  include(fuzz/instrument.cmake)  # every target of this tree: coverage for libFuzzer, ASan, UBSan
  add_subdirectory(config)
  add_subdirectory(proto)
  add_subdirectory(fuzz)
  return()
endif()
if(POVSTREAM_ADAPTOR_ONLY)
  find_package(MPI REQUIRED COMPONENTS C)
else()
  find_package(MPI REQUIRED COMPONENTS C CXX)
  find_package(spdlog REQUIRED)
  find_package(CLI11 REQUIRED)
endif()

add_compile_options(-Wall -Wextra)
include(GNUInstallDirs)

add_subdirectory(config)
add_subdirectory(proto)
add_subdirectory(adaptor)
if(POVSTREAM_ADAPTOR_ONLY)
  message(STATUS "povstream: adaptor only (POVSTREAM_ADAPTOR_ONLY): no server, solver, tests or benchmarks")
  include(cmake/install.cmake)
  return()
endif()
add_subdirectory(scene)
add_subdirectory(mesh)
add_subdirectory(server)
add_subdirectory(solver-mini)

include(cmake/install.cmake)  # the package a solver links: find_package(povstream) -> povstream::adaptor

if(POVSTREAM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(POVSTREAM_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
