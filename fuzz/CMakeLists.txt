# povstream's libFuzzer targets (`make fuzz`; docs/RELIABILITY.md, "Fuzzing"). Built only in a tree of their
# own (POVSTREAM_FUZZ=ON, clang): the top-level CMakeLists adds config and proto, instrumented
# (instrument.cmake), and this folder. Of the server only the sources the decoder and the ingest thread
# consist of are compiled, so that the tree stays small enough to build inside `make test`.
set(POVSTREAM_SERVER_SRC ${PROJECT_SOURCE_DIR}/server/src)
add_library(povstream_fuzz_server STATIC
  ${POVSTREAM_SERVER_SRC}/ack.cpp
  ${POVSTREAM_SERVER_SRC}/decode.cpp
  ${POVSTREAM_SERVER_SRC}/frame.cpp
  ${POVSTREAM_SERVER_SRC}/frame_assembler.cpp
  ${POVSTREAM_SERVER_SRC}/ingest.cpp
  ${POVSTREAM_SERVER_SRC}/run.cpp)
target_include_directories(povstream_fuzz_server PUBLIC ${PROJECT_SOURCE_DIR}/server/include ${POVSTREAM_SERVER_SRC})
target_link_libraries(povstream_fuzz_server PUBLIC povstream::config povstream::proto povstream::cell_mask cppzmq
                                                   spdlog::spdlog Threads::Threads)
target_compile_definitions(povstream_fuzz_server PRIVATE POVSTREAM_VERSION="${PROJECT_VERSION}")

function(povstream_fuzz_target name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()
povstream_fuzz_target(fuzz_decode povstream_fuzz_server)
povstream_fuzz_target(fuzz_ingest povstream_fuzz_server)
povstream_fuzz_target(fuzz_parameter_file povstream::config)
povstream_fuzz_target(fuzz_cell_mask povstream::cell_mask)

# Writes the wire-message seeds (fuzz/corpus/fuzz_decode, fuzz_ingest): real Headers serialized as the
# adaptor sends them. An ordinary program, not a fuzz target.
add_executable(make_seeds make_seeds.cpp)
target_link_libraries(make_seeds PRIVATE povstream_fuzz_server)
