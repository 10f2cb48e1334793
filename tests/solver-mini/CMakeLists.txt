# Tests of lbm-mini (solver-mini/): unit and physics tests of povstream::lbm (GoogleTest under MPI, 1 and
# 3 ranks), the `lbm { }` block parser, and runs of the lbm-mini executable (decomposition bit for bit,
# Poiseuille, instability, CLI errors, the adaptor path).
add_executable(povstream_lbm_tests
  mpi_gtest_main.cpp
  lattice_test.cpp
  physics_test.cpp
  moving_sphere_test.cpp
)
target_link_libraries(povstream_lbm_tests PRIVATE povstream::lbm GTest::gtest)
povstream_add_mpi_test(lbm.unit.1rank 1 $<TARGET_FILE:povstream_lbm_tests>)
povstream_add_mpi_test(lbm.unit.3ranks 3 $<TARGET_FILE:povstream_lbm_tests>)
# The moving sphere on 4 ranks as well (its force against one rank's, its owner while it crosses blocks).
povstream_add_mpi_test(lbm.sphere.4ranks 4 $<TARGET_FILE:povstream_lbm_tests> --gtest_filter=MovingSphere*)

# The free-surface solver (breaking dam): mass, the interface layer, a pool at rest, decompositions.
add_executable(povstream_lbm_free_surface_tests
  mpi_gtest_main.cpp
  free_surface_test.cpp
)
target_link_libraries(povstream_lbm_free_surface_tests PRIVATE povstream::lbm GTest::gtest)
povstream_add_mpi_test(lbm.free_surface.1rank 1 $<TARGET_FILE:povstream_lbm_free_surface_tests>)
povstream_add_mpi_test(lbm.free_surface.3ranks 3 $<TARGET_FILE:povstream_lbm_free_surface_tests>)

# The `lbm { }` block parser of the executable (solver-mini/app), with the real config parser; no MPI.
add_executable(povstream_lbm_block_tests
  lbm_block_test.cpp
  inner_block_test.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/../../solver-mini/app/lbm_block.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/../../solver-mini/app/inner_block.cpp
)
target_include_directories(povstream_lbm_block_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../solver-mini/app)
target_compile_definitions(povstream_lbm_block_tests PRIVATE
  LBM_SOLVER_CASES="${CMAKE_CURRENT_SOURCE_DIR}/../../solver-mini/cases")
target_link_libraries(povstream_lbm_block_tests PRIVATE povstream::lbm povstream::config GTest::gtest_main)
gtest_discover_tests(povstream_lbm_block_tests TEST_PREFIX "lbm.block." DISCOVERY_TIMEOUT 30)

set(LBM_CASES ${CMAKE_CURRENT_SOURCE_DIR}/cases)
set(LBM_OUT ${CMAKE_CURRENT_BINARY_DIR}/out)
file(MAKE_DIRECTORY ${LBM_OUT})
set(LBM_ENV "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1")

# The same case on 1, 2, 3 and 4 ranks gives the same fields, bit for bit.
foreach(n 1 2 3 4)
  povstream_add_mpi_test(lbm.decomp.run${n} ${n} $<TARGET_FILE:lbm-mini> ${LBM_CASES}/decomposition.prm
                         --dump-fields ${LBM_OUT}/decomp${n})
  set_tests_properties(lbm.decomp.run${n} PROPERTIES FIXTURES_SETUP lbm_decomp_${n})
endforeach()
foreach(n 2 3 4)
  add_test(NAME lbm.decomp.compare${n}
           COMMAND ${CMAKE_COMMAND} -DA=${LBM_OUT}/decomp1 -DB=${LBM_OUT}/decomp${n}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/compare_dumps.cmake)
  set_tests_properties(lbm.decomp.compare${n} PROPERTIES FIXTURES_REQUIRED "lbm_decomp_1;lbm_decomp_${n}")
endforeach()

# A moving sphere across the block borders: the same fields bit for bit on 1, 2 and 4 ranks.
foreach(n 1 2 4)
  povstream_add_mpi_test(lbm.sphere_decomp.run${n} ${n} $<TARGET_FILE:lbm-mini> ${LBM_CASES}/sphere_decomposition.prm
                         --dump-fields ${LBM_OUT}/sphere_decomp${n})
  set_tests_properties(lbm.sphere_decomp.run${n} PROPERTIES FIXTURES_SETUP lbm_sphere_decomp_${n})
endforeach()
foreach(n 2 4)
  add_test(NAME lbm.sphere_decomp.compare${n}
           COMMAND ${CMAKE_COMMAND} -DA=${LBM_OUT}/sphere_decomp1 -DB=${LBM_OUT}/sphere_decomp${n}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/compare_dumps.cmake)
  set_tests_properties(lbm.sphere_decomp.compare${n} PROPERTIES
                       FIXTURES_REQUIRED "lbm_sphere_decomp_1;lbm_sphere_decomp_${n}")
endforeach()

# The shipped validation case: plane Poiseuille on 2 ranks against the analytic parabola.
povstream_add_mpi_test(lbm.poiseuille.run 2 $<TARGET_FILE:lbm-mini>
                       ${CMAKE_CURRENT_SOURCE_DIR}/../../solver-mini/cases/poiseuille.prm --dump-fields ${LBM_OUT}/poiseuille)
set_tests_properties(lbm.poiseuille.run PROPERTIES FIXTURES_SETUP lbm_poiseuille)
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME lbm.poiseuille.check
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_poiseuille.py ${LBM_OUT}/poiseuille
                 20 4 4 1e-4 1.0 1e-10)
set_tests_properties(lbm.poiseuille.check PROPERTIES FIXTURES_REQUIRED lbm_poiseuille)

# Exit codes and messages of the executable (run_expect.cmake runs mpiexec itself).
function(lbm_expect name ranks code regex)
  add_test(NAME ${name}
           COMMAND ${CMAKE_COMMAND} -DMPIEXEC=${MPIEXEC_EXECUTABLE} -DRANKS=${ranks} -DCODE=${code}
                   "-DREGEX=${regex}" -DEXE=$<TARGET_FILE:lbm-mini> "-DARGS=${ARGN}"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/run_expect.cmake)
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${LBM_ENV}" PROCESSORS ${ranks})
endfunction()
lbm_expect(lbm.unstable 2 3 "lbm-mini: instability at step [0-9]+ in cell <[0-9]+,[0-9]+,[0-9]+>: (\\|u\\| = [0-9.e+-]+ > 0.3|rho = |\\|u\\| = nan)"
           ${LBM_CASES}/unstable.prm)
lbm_expect(lbm.help 1 0 "usage: lbm-mini FILE.prm.*lbm {.*domain" --help)
lbm_expect(lbm.no_file 1 2 "lbm-mini: no parameter file given")
lbm_expect(lbm.bad_key 1 2 "bad_key.prm:5:3: unknown key 'tua' in block 'lbm'" ${LBM_CASES}/bad_key.prm)
lbm_expect(lbm.bad_sphere 2 2 "bad_sphere.prm:5:5: unknown key 'speed' in sphere" ${LBM_CASES}/bad_sphere.prm)
lbm_expect(lbm.bad_boundary 1 2 "bad_boundary.prm:4:19: unknown boundary 'slip'" ${LBM_CASES}/bad_boundary.prm)

# The adaptor path: a povray block, frames put from 4 ranks to an endpoint where nothing listens
# (port 1: connection refused, the adaptor keeps going and close gives up after close_timeout 1 s).
lbm_expect(lbm.stream_smoke 4 0 "step 30/30 .*frames delivered 0 dropped [0-9]+.*never answered: 3 frames produced, [0-9]+ sent, 0 delivered" ${LBM_CASES}/stream_smoke.prm)
set_tests_properties(lbm.stream_smoke PROPERTIES ENVIRONMENT "${LBM_ENV};POVSTREAM_ENDPOINT=tcp://127.0.0.1:1")
# A sphere whose force turns NaN: the adaptor rejects its states on the rank, lbm-mini tells the first ones,
# counts all, and stops at the instability check (exit 3).
lbm_expect(lbm.sphere_rejected 2 3 "object states put 200, rejected [1-9][0-9]* \\(all ranks\\).*rank [01]: step [0-9]+: the adaptor rejected object states: .*object 0 \\(id 5\\) rejected: force\\[0\\] is nan \\(further rejections on this rank are only counted\\)"
           ${LBM_CASES}/sphere_unstable.prm)
set_tests_properties(lbm.sphere_rejected PROPERTIES ENVIRONMENT "${LBM_ENV};POVSTREAM_ENDPOINT=tcp://127.0.0.1:1")
# A povray block but no endpoint anywhere: the adaptor's error, exit code 2.
lbm_expect(lbm.no_endpoint 2 2 "lbm-mini: cannot open the povstream adaptor: .*no server endpoint"
           ${LBM_CASES}/../../../solver-mini/cases/canal.prm)
set_tests_properties(lbm.no_endpoint PROPERTIES ENVIRONMENT "${LBM_ENV};POVSTREAM_ENDPOINT=")

# The breaking dam (free surface) on 1, 2 and 4 ranks: fill levels, density and velocity bit for bit.
foreach(n 1 2 4)
  povstream_add_mpi_test(lbm.dam.run${n} ${n} $<TARGET_FILE:lbm-mini> ${LBM_CASES}/dam_small.prm
                         --dump-fields ${LBM_OUT}/dam${n})
  set_tests_properties(lbm.dam.run${n} PROPERTIES FIXTURES_SETUP lbm_dam_${n}
                       PASS_REGULAR_EXPRESSION "largest relative mass drift ([0-9.]+e-(1[2-9]|[2-9][0-9])|0)\n")
endforeach()
foreach(n 2 4)
  add_test(NAME lbm.dam.compare${n}
           COMMAND ${CMAKE_COMMAND} -DA=${LBM_OUT}/dam1 -DB=${LBM_OUT}/dam${n} "-DEXTS=rho;u;fill"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/compare_dumps.cmake)
  set_tests_properties(lbm.dam.compare${n} PROPERTIES FIXTURES_REQUIRED "lbm_dam_1;lbm_dam_${n}")
endforeach()
lbm_expect(lbm.dam.check 1 0 "free surface: 1 liquid box\\(es\\), gravity <0,0,-0.0002>"
           "--check ${CMAKE_CURRENT_SOURCE_DIR}/../../solver-mini/cases/dam.prm")
