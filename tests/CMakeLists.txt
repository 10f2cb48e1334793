# Tests mirror the source tree. Each folder registers its own tests with ctest.
# POVSTREAM_SHARED_DIR: optional material next to the checkout (the report's listings, data). Tests use their
# own fixtures; the conformance checks against the report's listings run only when they are there.
set(POVSTREAM_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH "optional: the report's listings and data")
find_program(POVRAY_EXECUTABLE povray REQUIRED)
find_program(MPIEXEC_EXECUTABLE_FOUND NAMES mpiexec REQUIRED)
include(GoogleTest)

# Runs a command under mpiexec with N ranks, oversubscribed, allowed as root (CI runs as root).
function(povstream_add_mpi_test name ranks)
  add_test(NAME ${name}
           COMMAND ${MPIEXEC_EXECUTABLE} --oversubscribe -n ${ranks} ${ARGN})
  set_tests_properties(${name} PROPERTIES
    ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1"
    PROCESSORS ${ranks})
endfunction()

# The test-support library (povstream::test_support) first: the folders below link it.
add_subdirectory(support)

foreach(sub config proto scene mesh adaptor server solver-mini e2e install slurm fuzz clients bench gallery)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
