# clients/walberla: three waLBerla applications with povstream. They need a waLBerla source tree, which
# povstream does not ship (GPLv3, and large): with WALBERLA_SOURCE set (make test WALBERLA_SOURCE=<dir>,
# or make test-walberla) this test builds them and runs their own tests; without it, it is skipped and says
# why.
add_test(NAME walberla.apps COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/walberla_apps.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(walberla.apps PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 1800 RUN_SERIAL TRUE PROCESSORS 2)
