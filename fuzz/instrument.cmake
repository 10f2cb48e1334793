# Included by the top-level CMakeLists when POVSTREAM_FUZZ is on, before the libraries are added: the
# project's own code is compiled with libFuzzer's coverage instrumentation and AddressSanitizer and
# UndefinedBehaviorSanitizer (any undefined behaviour aborts, so that libFuzzer records the input).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "POVSTREAM_FUZZ needs clang (configure with -DCMAKE_CXX_COMPILER=clang++)")
endif()
set(POVSTREAM_SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=undefined
                         -fno-omit-frame-pointer)
add_compile_options(-O1 -gline-tables-only -fsanitize=fuzzer-no-link ${POVSTREAM_SANITIZERS} -Wall -Wextra)
add_link_options(${POVSTREAM_SANITIZERS})
