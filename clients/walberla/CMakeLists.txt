# Three of waLBerla's own applications with povstream added, built against a waLBerla source tree and an
# installed povstream. Not part of povstream's own build: `make walberla WALBERLA_SOURCE=<dir>` configures
# this project (clients/walberla/build.sh) on a copy of that tree made by prepare-source.sh.
cmake_minimum_required(VERSION 3.25)
project(povstream_walberla_clients LANGUAGES C CXX)

set(WALBERLA_SOURCE "" CACHE PATH "a waLBerla source tree (prepared by prepare-source.sh)")
if(NOT EXISTS "${WALBERLA_SOURCE}/src/core")
  message(FATAL_ERROR "WALBERLA_SOURCE='${WALBERLA_SOURCE}' is not a waLBerla source tree")
endif()

# Only what the three apps use: no code generation, Python, OpenMesh, documentation, or waLBerla's own
# tests, benchmarks and apps.
foreach(opt BUILD_TESTS BUILD_BENCHMARKS BUILD_TOOLS BUILD_TUTORIALS BUILD_EXAMPLES BUILD_SHOWCASES BUILD_DOC
            BUILD_WITH_CODEGEN BUILD_WITH_PYTHON BUILD_WITH_OPENMESH BUILD_WITH_CUDA BUILD_WITH_HIP
            GIT_SUBMODULE_AUTO)
  set(WALBERLA_${opt} OFF CACHE BOOL "" FORCE)
endforeach()
set(WALBERLA_BUILD_WITH_MPI ON CACHE BOOL "" FORCE)
set(WALBERLA_LOG_SKIPPED OFF CACHE BOOL "" FORCE)
add_subdirectory(${WALBERLA_SOURCE} walberla EXCLUDE_FROM_ALL)
waLBerla_import()

find_package(povstream REQUIRED)
set(POVSTREAM_BIN "" CACHE PATH "povstream's bin directory (povstream serve, for the tests)")

# povstream_walberla_app(NAME ORIGINAL PATCH LIBS...): NAME.cpp is waLBerla's ORIGINAL (a path in its
# source tree) with PATCH applied: the repository keeps only the lines povstream adds, never waLBerla's code.
function(povstream_walberla_app name original patch)
  set(src ${CMAKE_CURRENT_BINARY_DIR}/${name}.cpp)
  add_custom_command(
    OUTPUT ${src}
    COMMAND patch --quiet --forward --reject-file=- -o ${src} ${WALBERLA_SOURCE}/${original}
            ${CMAKE_CURRENT_SOURCE_DIR}/${patch}
    DEPENDS ${WALBERLA_SOURCE}/${original} ${CMAKE_CURRENT_SOURCE_DIR}/${patch}
    COMMENT "${name}.cpp: waLBerla's ${original} with povstream added (${patch})"
    VERBATIM)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE ${ARGN} povstream::adaptor)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endfunction()

enable_testing()
add_subdirectory(channel)
add_subdirectory(dam_break)
add_subdirectory(fluidized_bed)
add_subdirectory(finalize)
add_subdirectory(field_kinds)

# The apps' tests: real waLBerla runs, streamed to a real `povstream serve`, checked against waLBerla's
# own VTK output of the same steps (clients/walberla/tests).
set(POVSTREAM_WALBERLA_TESTS ${CMAKE_CURRENT_SOURCE_DIR}/tests)
function(povstream_walberla_test name)
  add_test(NAME walberla.${name} COMMAND ${ARGN})
  set_tests_properties(walberla.${name} PROPERTIES TIMEOUT 600 ENVIRONMENT
    "POVSTREAM_BIN=${POVSTREAM_BIN};APP_BIN=${PROJECT_BINARY_DIR}/bin;WORK=${PROJECT_BINARY_DIR}/test-work/${name}")
endfunction()
povstream_walberla_test(channel.1rank.fzyx ${POVSTREAM_WALBERLA_TESTS}/channel_vs_vtk.sh 1 fzyx 1 seamless "4,2,2" "16,12,10" false)
povstream_walberla_test(channel.2ranks.zyxf ${POVSTREAM_WALBERLA_TESTS}/channel_vs_vtk.sh 2 zyxf 2 patches "4,2,2" "16,12,10" false)
povstream_walberla_test(channel.4ranks.cartesian ${POVSTREAM_WALBERLA_TESTS}/channel_vs_vtk.sh 4 fzyx 1 seamless "2,2,1" "32,12,20" true)
povstream_walberla_test(channel.4ranks.zyxf ${POVSTREAM_WALBERLA_TESTS}/channel_vs_vtk.sh 4 zyxf 3 seamless "4,3,2" "16,8,10" false)
povstream_walberla_test(dam_break.4ranks ${POVSTREAM_WALBERLA_TESTS}/dam_break_mesh.sh 4)
povstream_walberla_test(fluidized_bed.1rank ${POVSTREAM_WALBERLA_TESTS}/fluidized_bed_objects.sh 1)
povstream_walberla_test(fluidized_bed.4ranks ${POVSTREAM_WALBERLA_TESTS}/fluidized_bed_objects.sh 4)
povstream_walberla_test(finalize_order ${POVSTREAM_WALBERLA_TESTS}/finalize_order.sh)
povstream_walberla_test(field_kinds.2ranks ${POVSTREAM_WALBERLA_TESTS}/field_kinds.sh 2)
