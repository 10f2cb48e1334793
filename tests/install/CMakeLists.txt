# The installed package, used from outside the tree (run.sh): cmake --install, consumer solvers built with
# find_package(povstream) (C, C++, and Fortran when the build has the module) and with a plain Makefile
# through pkg-config (C, Fortran), streaming to the installed `povstream serve`.
if(TARGET povstream_fortran)
  set(POVSTREAM_INSTALL_TEST_FORTRAN 1)
else()
  set(POVSTREAM_INSTALL_TEST_FORTRAN 0)
endif()
add_test(NAME install.consumer
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run.sh ${PROJECT_BINARY_DIR} ${POVSTREAM_INSTALL_TEST_FORTRAN})
set_tests_properties(install.consumer PROPERTIES TIMEOUT 300 PROCESSORS 2 RUN_SERIAL TRUE)
# The compute-node build (POVSTREAM_ADAPTOR_ONLY=ON), configured from this source tree in a fresh directory
# without spdlog, CLI11, GoogleTest, Benchmark, POV-Ray or FFmpeg, installed, and used by the consumer.
add_test(NAME install.adaptor_only
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/adaptor_only.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}
                 ${CMAKE_C_COMPILER} ${CMAKE_CXX_COMPILER})
set_tests_properties(install.adaptor_only PROPERTIES TIMEOUT 900 PROCESSORS 2)
