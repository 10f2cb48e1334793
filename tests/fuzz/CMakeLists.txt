# A short bounded pass of every libFuzzer target (fuzz/): fuzz/run.sh builds the fuzz tree with clang in
# the build directory's fuzz/ (ccache when there is one) and runs each target about 5 s from the
# checked-in corpus. Skipped, saying why, when clang or its libFuzzer runtime is not installed.
# `make fuzz` runs them longer.
add_test(NAME fuzz.short
         COMMAND bash ${PROJECT_SOURCE_DIR}/fuzz/run.sh --build ${CMAKE_BINARY_DIR}/fuzz-tree --fresh --seconds 5)
set_tests_properties(fuzz.short PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900 PROCESSORS 2
                                           ENVIRONMENT "JOBS=2")
