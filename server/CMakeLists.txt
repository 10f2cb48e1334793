# povstream::server — ingest, frame assembly, writing, rendering; and the `povstream` executable
# (serve, render, movie, df3, check) built on it.
# manifest.tsv checksums: CRC-32 from zlib.
find_package(ZLIB REQUIRED)
include(ingest_sources.cmake)
add_library(povstream_server
  ${POVSTREAM_SERVER_INGEST_SOURCES}
  src/cluster/comm.cpp
  src/cluster/job.cpp
  src/cluster/mpi_comm.cpp
  src/cluster/payload_exchange.cpp
  src/cluster/written.cpp
  src/frame_pipeline.cpp
  src/frame_writer.cpp
  src/manifest.cpp
  src/movie.cpp
  src/preview.cpp
  src/process.cpp
  src/render_pool.cpp
  src/render_slurm.cpp
  src/resend_throttle.cpp
  src/router.cpp
  src/run_dir.cpp
  src/run_session.cpp
  src/security.cpp
  src/serve_tally.cpp
  src/server.cpp
  src/session_threads.cpp
  src/stages/cellfield_stage.cpp
  src/stages/densfield_stage.cpp
  src/stages/objects_stage.cpp
  src/stages/stages.cpp
  src/stages/surface_blocks.cpp
  src/stages/surface_slabs.cpp
  src/stages/surface_stage.cpp
  src/stages/vectorfield_stage.cpp)
add_library(povstream::server ALIAS povstream_server)
target_include_directories(povstream_server PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(povstream_server
  PUBLIC povstream::scene povstream::config povstream::mesh cppzmq Threads::Threads
  PRIVATE povstream::proto povstream::cell_mask spdlog::spdlog ZLIB::ZLIB
  PUBLIC MPI::MPI_C)
# The Ack's server name ("povstream serve 0.1.0 (protocol 4)").
target_compile_definitions(povstream_server PRIVATE POVSTREAM_VERSION="${PROJECT_VERSION}")

# The server's internal headers (src/: ingest, decode, the router, the render backends, ...), exported
# deliberately for the tests that test those parts through them (they link povstream::server beside it).
# For tests/ only, never installed; the fuzz tree does not build this folder and names src/ itself.
add_library(povstream_server_internal INTERFACE)
add_library(povstream::server_internal ALIAS povstream_server_internal)
target_include_directories(povstream_server_internal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)

add_executable(povstream
  cli/main.cpp
  cli/options.cpp
  cli/signals.cpp
  cli/serve.cpp
  cli/serve_job.cpp
  cli/security_options.cpp
  cli/keygen.cpp
  cli/render.cpp
  cli/render_options.cpp
  cli/movie.cpp
  cli/df3.cpp
  cli/check.cpp
  cli/cells.cpp
  cli/mesh.cpp
  cli/preview_options.cpp
  cli/progress.cpp)
target_include_directories(povstream PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)  # cluster/job.hpp
target_link_libraries(povstream PRIVATE povstream::server povstream::scene povstream::config povstream::mesh
                                         CLI11::CLI11 spdlog::spdlog)
