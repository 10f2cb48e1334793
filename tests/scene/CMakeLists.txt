# Tests of povstream::scene: quantization and df3 files, the offline df3 tool, the SDL text (against the
# tests' own fixtures in fixtures/, and against the report's Listings 6 and 8 when POVSTREAM_SHARED_DIR has
# them: skipped otherwise) and complete output directories rendered by the real POV-Ray.
# POVSTREAM_SHARED_DIR and POVRAY_EXECUTABLE come from tests/CMakeLists.txt.
find_file(POVSTREAM_SPIRAL_DF3 spiral.df3
  PATHS /usr/share/povray-3.7/include /usr/share/povray/include /usr/local/share/povray-3.7/include
  NO_DEFAULT_PATH)
add_executable(povstream_scene_tests
  support.cpp
  quantize_test.cpp
  df3_io_test.cpp
  df3_tool_test.cpp
  sdl_test.cpp
  listings_test.cpp
  render_test.cpp
  cellfield_test.cpp
  objects_test.cpp
  camera_follow_test.cpp
  legend_test.cpp
  area_lights_test.cpp
  streamlines_test.cpp
)
target_link_libraries(povstream_scene_tests PRIVATE povstream::scene povstream::config povstream::test_support
                                                    GTest::gtest_main)
target_compile_definitions(povstream_scene_tests PRIVATE
  POVSTREAM_SCENE_FIXTURES="${CMAKE_CURRENT_SOURCE_DIR}/fixtures"
  POVSTREAM_DEMO_CASES="${PROJECT_SOURCE_DIR}/solver-mini/cases"
  POVSTREAM_SHARED_DIR="${POVSTREAM_SHARED_DIR}"
  POVRAY_EXECUTABLE="${POVRAY_EXECUTABLE}"
  POVSTREAM_SPIRAL_DF3="${POVSTREAM_SPIRAL_DF3}")
gtest_discover_tests(povstream_scene_tests TEST_PREFIX "scene." DISCOVERY_TIMEOUT 30)
# The quantizer's other code paths (the CPU's best is picked at run time; these force the lower ones).
foreach(isa baseline avx2)
  add_test(NAME scene.Quantizer.isa_${isa}
           COMMAND povstream_scene_tests --gtest_filter=Quantizer.*:RawToDf3.*:TricubicHeadroom.*)
  # Quantizer.UsesTheRequestedInstructionSet skips on a CPU without the kernel: ctest reports it skipped.
  set_tests_properties(scene.Quantizer.isa_${isa} PROPERTIES ENVIRONMENT POVSTREAM_QUANTIZER_ISA=${isa}
                       SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\] Quantizer.UsesTheRequestedInstructionSet")
endforeach()
