# Benchmarks (Google Benchmark). Timing is not pass/fail: nothing here is registered with ctest.
# `make bench` (bench/run-benchmarks.sh) builds and runs them all; docs/BENCHMARKS.md has the numbers.
#   bench_adaptor   adaptor time per frame vs memcpy of the shipped bytes
#   bench_solver_frame  the same inside lbm-mini's time loop (every frame follows a real LBM step)
#   bench_ingest    server ingest rate vs raw ZeroMQ PUSH/PULL of the same messages
#   bench_quantize  df3 quantization: speed vs memcpy, and error vs its bound
#   bench_insitu    a frame streamed vs written in situ as the report's module does (MPI; its own table)
set(POVSTREAM_BENCH_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "benchmark inputs (fuel-64.txt)")

add_library(povstream_bench_common INTERFACE)
target_include_directories(povstream_bench_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(povstream_bench_common INTERFACE benchmark::benchmark Threads::Threads)

add_executable(bench_adaptor bench_adaptor.cpp)
target_link_libraries(bench_adaptor PRIVATE povstream_bench_common povstream::adaptor povstream::config cppzmq)
target_include_directories(bench_adaptor PRIVATE ${PROJECT_SOURCE_DIR}/adaptor/src)
# Its reference copy of the adaptor's extraction loops must be compiled as adaptor/src/extract.cpp is.
set_source_files_properties(bench_adaptor.cpp PROPERTIES COMPILE_OPTIONS "-O3;-fno-math-errno;-ffp-contract=off")

add_executable(bench_solver_frame bench_solver_frame.cpp)
target_link_libraries(bench_solver_frame PRIVATE povstream_bench_common povstream::adaptor povstream::config
                                                 povstream::lbm cppzmq)
target_include_directories(bench_solver_frame PRIVATE ${PROJECT_SOURCE_DIR}/adaptor/src)

# Not Google Benchmark: the machine facts behind bench_adaptor's write-back step, printed (BENCHMARKS.md §1).
add_executable(probe_writeback probe_writeback.cpp)

add_executable(bench_ingest bench_ingest.cpp)
target_link_libraries(bench_ingest PRIVATE povstream_bench_common povstream::server povstream::adaptor
                                           povstream::proto cppzmq spdlog::spdlog)

add_executable(bench_quantize bench_quantize.cpp)
target_link_libraries(bench_quantize PRIVATE povstream_bench_common povstream::scene)
target_compile_definitions(bench_quantize PRIVATE POVSTREAM_FUEL64="${POVSTREAM_BENCH_DATA}/fuel-64.txt")

# Not Google Benchmark: an MPI program that prints its own table row; run-benchmarks.sh starts the server.
add_executable(bench_insitu bench_insitu.cpp ${PROJECT_SOURCE_DIR}/solver-mini/app/lbm_block.cpp)
target_link_libraries(bench_insitu PRIVATE povstream_bench_common povstream::adaptor povstream::config
                                           povstream::lbm povstream::scene)
target_include_directories(bench_insitu PRIVATE ${PROJECT_SOURCE_DIR}/solver-mini/app)
target_compile_definitions(bench_insitu PRIVATE
                           POVSTREAM_CANAL_PRM="${PROJECT_SOURCE_DIR}/solver-mini/cases/canal.prm")
