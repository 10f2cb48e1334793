# End to end: real processes (mpiexec, lbm-mini, povstream serve, povray, ffmpeg) over real sockets.
foreach(t stream_4_ranks ranks_identical server_after_solver no_server df3_tool_matches_server cli
    serve_sigint render_interrupt cli_errors movie_frames cellfield_listing10 sphere_rank_border
    render_queue serve_many_runs server_restart server_replaced server_stalled curve legend_canal legend_sphere legend_porous
    streamlines_canal streamlines_poiseuille)
  add_test(NAME e2e.${t} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${t}.sh $<TARGET_FILE_DIR:povstream>)
  set_tests_properties(e2e.${t} PROPERTIES TIMEOUT 300 PROCESSORS 2 RUN_SERIAL TRUE
    ENVIRONMENT "POVSTREAM_SHARED_DIR=${POVSTREAM_SHARED_DIR}")
endforeach()

# A linear field through the public adaptor API, a real server and POV-Ray's interpolation.
add_executable(povstream_linear_solver interp/linear_solver.cpp)
target_link_libraries(povstream_linear_solver PRIVATE povstream::adaptor MPI::MPI_C)
# The solver's own density at the cell centres of an interpolated DensField (lbm-mini --dump-fields).
foreach(t interp_linear interp_lbm_centres)
  add_test(NAME e2e.${t} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${t}.sh $<TARGET_FILE_DIR:povstream>)
  set_tests_properties(e2e.${t} PROPERTIES TIMEOUT 300 PROCESSORS 2 RUN_SERIAL TRUE)
endforeach()

# Listing 3's objects through the public adaptor API on 2 ranks, a real server and POV-Ray's pixels.
add_executable(povstream_listing3_solver objects/listing3_solver.cpp)
target_link_libraries(povstream_listing3_solver PRIVATE povstream::adaptor povstream::config MPI::MPI_C)
add_test(NAME e2e.objects_listing3
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/objects_listing3.sh $<TARGET_FILE_DIR:povstream>
                 $<TARGET_FILE:povstream_listing3_solver>)
set_tests_properties(e2e.objects_listing3 PROPERTIES TIMEOUT 300 PROCESSORS 2 RUN_SERIAL TRUE
  ENVIRONMENT "POVSTREAM_SHARED_DIR=${POVSTREAM_SHARED_DIR}")
# The breaking dam (issue 11): lbm-mini's free surface through the server, rendered with the water of
# Listings 11-12 and photons; the pixels against the solver's fill levels.
add_test(NAME e2e.dam_freesurface COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/dam_freesurface.sh $<TARGET_FILE_DIR:povstream>)
set_tests_properties(e2e.dam_freesurface PROPERTIES TIMEOUT 600 PROCESSORS 2 RUN_SERIAL TRUE)
# The preview directory in headless Chromium (real server, ranks, povray); the page's legend and stepping
# through its strip in Chromium driven by Selenium; progress on a terminal and off it.
foreach(t preview_page preview_browse progress)
  add_test(NAME e2e.${t} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${t}.sh $<TARGET_FILE_DIR:povstream>)
  set_tests_properties(e2e.${t} PROPERTIES TIMEOUT 300 PROCESSORS 2 RUN_SERIAL TRUE)
endforeach()
# A standing server killed with SIGKILL and started again on the same --out: a run resumes in its
# directory (a hand-made rank with a chosen run id, tests/server/wire_client.hpp; and lbm-mini mid-run).
add_executable(povstream_wire_rank restart/wire_rank.cpp ${PROJECT_SOURCE_DIR}/tests/server/wire_client.cpp)
target_include_directories(povstream_wire_rank PRIVATE ${PROJECT_SOURCE_DIR}/tests/server)
target_link_libraries(povstream_wire_rank PRIVATE povstream::proto povstream::config cppzmq povstream::test_support)
add_test(NAME e2e.serve_kill9_resume
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/serve_kill9_resume.sh $<TARGET_FILE_DIR:povstream>
                 $<TARGET_FILE:povstream_wire_rank>)
set_tests_properties(e2e.serve_kill9_resume PROPERTIES TIMEOUT 300 PROCESSORS 2 RUN_SERIAL TRUE)
# A rank that dies (kill -9) or stops (kill -STOP) while the others go on: the solver is fork_ranks
# (tests/support), whose ranks are processes of their own with the real adaptor over socket pairs.
add_executable(povstream_fork_ranks ${PROJECT_SOURCE_DIR}/tests/support/fork_ranks.cpp)
target_link_libraries(povstream_fork_ranks PRIVATE povstream::adaptor)
foreach(t rank_dies rank_stops)
  add_test(NAME e2e.${t} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${t}.sh $<TARGET_FILE_DIR:povstream>
                                 $<TARGET_FILE:povstream_fork_ranks>)
  set_tests_properties(e2e.${t} PROPERTIES TIMEOUT 300 PROCESSORS 2 RUN_SERIAL TRUE)
endforeach()
# Disk full or unwritable output (issue 12): a fault-injection library (LD_PRELOAD) that fails writes under
# a directory while a control file exists, a real full tmpfs (in a user and mount namespace), and a reader
# polling the output directory for partial files.
add_library(povstream_faultfs SHARED ${PROJECT_SOURCE_DIR}/tests/support/faultfs.c)
target_link_libraries(povstream_faultfs PRIVATE ${CMAKE_DL_LIBS})
foreach(t disk_fault disk_full_tmpfs output_reader_render)
  add_test(NAME e2e.${t} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${t}.sh $<TARGET_FILE_DIR:povstream>
                 $<TARGET_FILE:povstream_faultfs> ${PROJECT_SOURCE_DIR}/tests/support/output_reader.py)
  set_tests_properties(e2e.${t} PROPERTIES TIMEOUT 300 PROCESSORS 2 RUN_SERIAL TRUE SKIP_RETURN_CODE 77)
endforeach()
# Hostile and broken input: a barrage of malformed messages of every class beside a live lbm-mini run
# (tests/server/hostile_client.cpp); the run's frames intact, the server's RSS bounded, SIGTERM clean.
add_test(NAME e2e.hostile_barrage
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/hostile_barrage.sh $<TARGET_FILE_DIR:povstream>
                 $<TARGET_FILE:povstream_hostile_client>)
set_tests_properties(e2e.hostile_barrage PROPERTIES TIMEOUT 300 PROCESSORS 2 RUN_SERIAL TRUE)

# `povstream serve` as one MPI job of K = 1, 2, 3 processes (issue 23): the same bytes for every K, one case
# per test so that each shows up (and fits its timeout) on its own.
foreach(c canal porous sphere dam)
  add_test(NAME e2e.cluster_identical_${c}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cluster_identical.sh $<TARGET_FILE_DIR:povstream> ${c})
  set_tests_properties(e2e.cluster_identical_${c} PROPERTIES TIMEOUT 600 PROCESSORS 2 RUN_SERIAL TRUE)
endforeach()
# One server process killed mid-run: the job ends, the solver goes on, a new job resumes the run.
add_test(NAME e2e.cluster_kill COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cluster_kill.sh $<TARGET_FILE_DIR:povstream>)
set_tests_properties(e2e.cluster_kill PROPERTIES TIMEOUT 300 PROCESSORS 2 RUN_SERIAL TRUE)
# Runs one after the other and at once, on a 2-process server job.
add_test(NAME e2e.serve_many_runs_k2
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/serve_many_runs.sh $<TARGET_FILE_DIR:povstream> 2)
set_tests_properties(e2e.serve_many_runs_k2 PROPERTIES TIMEOUT 300 PROCESSORS 2 RUN_SERIAL TRUE)
# More server processes than solver ranks; CURVE across the processes.
add_test(NAME e2e.cluster_edges COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cluster_edges.sh $<TARGET_FILE_DIR:povstream>)
set_tests_properties(e2e.cluster_edges PROPERTIES TIMEOUT 300 PROCESSORS 2 RUN_SERIAL TRUE)
# Process 0 cannot open the run's outputs: nothing is written anywhere, and no process waits for it.
add_test(NAME e2e.cluster_unwritable
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cluster_unwritable.sh $<TARGET_FILE_DIR:povstream>)
set_tests_properties(e2e.cluster_unwritable PROPERTIES TIMEOUT 300 PROCESSORS 2 RUN_SERIAL TRUE)
