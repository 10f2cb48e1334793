# The installed package, used from outside the tree (run.sh): cmake --install, a consumer solver built with
# find_package(povstream), streaming to the installed `povstream serve`.
add_test(NAME install.consumer COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run.sh ${PROJECT_BINARY_DIR})
set_tests_properties(install.consumer PROPERTIES TIMEOUT 300 PROCESSORS 2 RUN_SERIAL TRUE)
