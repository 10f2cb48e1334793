# Benchmarks (Google Benchmark). Timing is not pass/fail: no benchmark figure is checked by ctest (the tests
# at the end only check that bench_quantize runs its fuel case without the optional data file).
# `make bench` (bench/run-benchmarks.sh) builds and runs them all; docs/BENCHMARKS.md has the numbers.
#   bench_adaptor   adaptor time per frame vs memcpy of the shipped bytes
#   bench_solver_frame  the same inside lbm-mini's time loop (every frame follows a real LBM step)
#   bench_ingest    server ingest rate vs raw ZeroMQ DEALER/ROUTER of the same messages
#   bench_assembly  the server's assembly of a frame against the rank count and the frame's bytes
#   bench_curve     CURVE against plaintext: server ingest and adaptor->server, the adaptor's cost per frame
#   bench_quantize  df3 quantization: speed vs memcpy, and error vs its bound
#   bench_objects   rigid objects: adaptor per object, Objects stage per frame
#   bench_streamlines  the VectorField's streamline integrator: lines and points per second vs its error,
#                      against vtkStreamTracer when VTK is found
#   bench_insitu    a frame streamed vs written in situ as the report's module does (MPI; its own table)
#   bench_cluster   a K-process server (mpiexec -n K): ingest, stages, bytes exchanged, publish (MPI; JSON)
# Optional inputs: fuel-64.txt, a real CFD volume. Without it bench_quantize generates a volume like it
# (and says so); POVSTREAM_FUEL64=FILE or POVSTREAM_FUEL64=generated choose at run time.
set(POVSTREAM_BENCH_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "optional benchmark inputs (fuel-64.txt)")

add_library(povstream_bench_common INTERFACE)
target_include_directories(povstream_bench_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(povstream_bench_common INTERFACE benchmark::benchmark Threads::Threads)

add_executable(bench_adaptor bench_adaptor.cpp)
target_link_libraries(bench_adaptor PRIVATE povstream_bench_common povstream::adaptor povstream::config
                                            povstream::proto cppzmq)
target_include_directories(bench_adaptor PRIVATE ${PROJECT_SOURCE_DIR}/adaptor/src)
# Its reference copy of the adaptor's extraction loops must be compiled as adaptor/src/extract.cpp is.
set_source_files_properties(bench_adaptor.cpp PROPERTIES COMPILE_OPTIONS "-O3;-fno-math-errno;-ffp-contract=off")

add_executable(bench_solver_frame bench_solver_frame.cpp)
target_link_libraries(bench_solver_frame PRIVATE povstream_bench_common povstream::adaptor povstream::config
                                                 povstream::lbm povstream::proto cppzmq)
target_include_directories(bench_solver_frame PRIVATE ${PROJECT_SOURCE_DIR}/adaptor/src)

# Rigid objects: the adaptor per object, the server's Objects stage per frame (bench_objects_parse.sh adds
# POV-Ray's parse time of the scenes bench_objects --write-scene writes).
add_executable(bench_objects bench_objects.cpp)
target_link_libraries(bench_objects PRIVATE povstream_bench_common povstream::adaptor povstream::server
                                            povstream::proto povstream::cell_mask cppzmq)

# Not Google Benchmark: the machine facts behind bench_adaptor's write-back step, printed (BENCHMARKS.md §1).
add_executable(probe_writeback probe_writeback.cpp)

add_executable(bench_ingest bench_ingest.cpp)
target_link_libraries(bench_ingest PRIVATE povstream_bench_common povstream::server povstream::adaptor
                                           povstream::proto cppzmq spdlog::spdlog)

# The server's assembly of a frame from 1 to 64 simulated ranks, against the frame's bytes (make report).
add_executable(bench_assembly bench_assembly.cpp)
target_link_libraries(bench_assembly PRIVATE povstream_bench_common povstream::server povstream::proto cppzmq
                                             spdlog::spdlog)

# CURVE against plaintext on the ingest path (docs/BENCHMARKS.md §12).
add_executable(bench_curve bench_curve.cpp)
target_link_libraries(bench_curve PRIVATE povstream_bench_common povstream::server povstream::adaptor
                                          povstream::proto cppzmq spdlog::spdlog)

# The VectorField's streamlines: lines and points per second against the radius error of a rotation.
# With VTK's FiltersFlowPaths also vtkStreamTracer on the same field and seeds, the reference to beat (a
# library of its own, as bench_mesh's, so that VTK's headers stay out of the benchmark).
add_executable(bench_streamlines bench_streamlines.cpp)
target_link_libraries(bench_streamlines PRIVATE povstream_bench_common povstream::scene)
find_package(VTK QUIET COMPONENTS CommonCore CommonDataModel FiltersFlowPaths)
if(VTK_FOUND)
  message(STATUS "povstream: bench_streamlines compares with VTK ${VTK_VERSION}'s vtkStreamTracer")
  add_library(povstream_bench_streamlines_vtk STATIC streamlines_vtk.cpp)
  target_link_libraries(povstream_bench_streamlines_vtk PRIVATE povstream::scene VTK::CommonCore
                                                                VTK::CommonDataModel VTK::FiltersFlowPaths)
  target_link_libraries(bench_streamlines PRIVATE povstream_bench_streamlines_vtk)
  target_compile_definitions(bench_streamlines PRIVATE POVSTREAM_HAVE_VTK=1)
else()
  message(STATUS "povstream: VTK (FiltersFlowPaths) not found: bench_streamlines runs without vtkStreamTracer")
endif()

add_executable(bench_quantize bench_quantize.cpp)
target_link_libraries(bench_quantize PRIVATE povstream_bench_common povstream::scene)
target_compile_definitions(bench_quantize PRIVATE POVSTREAM_FUEL64="${POVSTREAM_BENCH_DATA}/fuel-64.txt")

# The fuel case runs on the generated volume, on request and (where the file is absent) by default.
if(POVSTREAM_BUILD_TESTS)
  set(fuel_args --benchmark_filter=Quantize/fuel --benchmark_repetitions=1)
  add_test(NAME bench.quantize.generated_fuel COMMAND bench_quantize ${fuel_args})
  set_tests_properties(bench.quantize.generated_fuel PROPERTIES ENVIRONMENT POVSTREAM_FUEL64=generated
    PASS_REGULAR_EXPRESSION "Input fuel_generated_f32: generated \\(POVSTREAM_FUEL64=generated\\)"
    FAIL_REGULAR_EXPRESSION "skipped|ERROR|fuel_f32/")
  if(NOT EXISTS "${POVSTREAM_BENCH_DATA}/fuel-64.txt")
    add_test(NAME bench.quantize.without_fuel_file COMMAND bench_quantize ${fuel_args})
    set_tests_properties(bench.quantize.without_fuel_file PROPERTIES ENVIRONMENT POVSTREAM_FUEL64=
      PASS_REGULAR_EXPRESSION "\\| fuel_generated_f32/p4 \\| 0.262 \\|.*Input fuel_generated_f32: generated \\(no fuel-64.txt"
      FAIL_REGULAR_EXPRESSION "skipped|ERROR")
  endif()
endif()

# Not Google Benchmark: bytes on the wire of CellField masks against the raw flag field, printed.
add_executable(bench_cell_mask_bytes cell_mask_bytes.cpp)
target_link_libraries(bench_cell_mask_bytes PRIVATE povstream::adaptor povstream::config povstream::proto
                                                    povstream::cell_mask)
target_include_directories(bench_cell_mask_bytes PRIVATE ${PROJECT_SOURCE_DIR}/adaptor/src)

# Not Google Benchmark: seeded synthetic flag fields for bench_cells.sh and the CellField render tests.
add_executable(gen_cells gen_cells.cpp)

# Not Google Benchmark: an MPI program that prints its own table row; run-benchmarks.sh starts the server.
add_executable(bench_insitu bench_insitu.cpp ${PROJECT_SOURCE_DIR}/solver-mini/app/lbm_block.cpp)
target_link_libraries(bench_insitu PRIVATE povstream_bench_common povstream::adaptor povstream::config
                                           povstream::lbm povstream::scene)
target_include_directories(bench_insitu PRIVATE ${PROJECT_SOURCE_DIR}/solver-mini/app)
target_compile_definitions(bench_insitu PRIVATE
                           POVSTREAM_CANAL_PRM="${PROJECT_SOURCE_DIR}/solver-mini/cases/canal.prm")

# Not Google Benchmark: a K-process server against K (mpiexec -n K; the report's `cluster` measure): each
# process ingests its share of a frame (the real Ingest) and writes it with the real stages and pipeline;
# prints JSON on process 0.
add_executable(bench_cluster bench_cluster.cpp)
target_link_libraries(bench_cluster PRIVATE povstream::server povstream::server_internal povstream::adaptor
                                            povstream::config povstream::proto povstream::cell_mask cppzmq
                                            spdlog::spdlog MPI::MPI_C)
target_include_directories(bench_cluster PRIVATE ${PROJECT_SOURCE_DIR}/adaptor/src)

# Not Google Benchmark: the free surface's band on the rank (time against memcpy, bytes against dense),
# and the frame rate the server's FreeSurface stage sustains while frames keep arriving; both printed.
add_executable(bench_surface_band surface_band.cpp)
target_link_libraries(bench_surface_band PRIVATE povstream::adaptor povstream::config povstream::proto
                                                 povstream::cell_mask)
target_include_directories(bench_surface_band PRIVATE ${PROJECT_SOURCE_DIR}/adaptor/src)
add_executable(bench_surface_stage surface_stage.cpp)
target_link_libraries(bench_surface_stage PRIVATE povstream::server povstream::adaptor povstream::config
                                                  povstream::mesh povstream::proto povstream::cell_mask cppzmq)
target_include_directories(bench_surface_stage PRIVATE ${PROJECT_SOURCE_DIR}/adaptor/src)

# Not Google Benchmark: marching cubes against VTK's vtkFlyingEdges3D (optional: only when VTK is found;
# POVSTREAM_WITH_VTK=1 deploy/install-deps.sh installs it) and the mesh accuracy tables, printed.
add_executable(bench_mesh bench_mesh.cpp)
target_link_libraries(bench_mesh PRIVATE povstream::mesh)
add_executable(bench_simplify simplify.cpp)  # the report's `simplify` measure
target_link_libraries(bench_simplify PRIVATE povstream::mesh)
add_executable(bench_mesh_accuracy mesh_accuracy.cpp)
target_link_libraries(bench_mesh_accuracy PRIVATE povstream::mesh)
find_package(VTK QUIET COMPONENTS CommonCore CommonDataModel FiltersCore)
if(VTK_FOUND)
  message(STATUS "povstream: bench_mesh compares with VTK ${VTK_VERSION}")
  add_library(povstream_bench_mesh_vtk STATIC mesh_vtk.cpp)
  target_link_libraries(povstream_bench_mesh_vtk PRIVATE ${VTK_LIBRARIES})
  target_link_libraries(bench_mesh PRIVATE povstream_bench_mesh_vtk)
  target_compile_definitions(bench_mesh PRIVATE POVSTREAM_HAVE_VTK=1)
else()
  message(STATUS "povstream: VTK not found: bench_mesh runs without the vtkFlyingEdges3D reference")
endif()
add_subdirectory(soak)

# Not Google Benchmark: a serial solver whose server goes away or stalls (bench_server_gone.sh, §14).
add_executable(server_gone_driver server_gone_driver.cpp)
target_link_libraries(server_gone_driver PRIVATE povstream::adaptor)

# Not Google Benchmark: the solver of the report's DensField measures (bench/report/measures/densfield.py,
# isosurface.py): streams a float64 volume (a solver's dump, an analytic field) through the adaptor (MPI).
add_executable(bench_field_source field_source.cpp)
target_link_libraries(bench_field_source PRIVATE povstream::adaptor MPI::MPI_C)
if(POVSTREAM_BUILD_TESTS)
  add_test(NAME bench.field_source.ships_the_volume
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/field_source_test.sh $<TARGET_FILE_DIR:povstream>)
endif()
