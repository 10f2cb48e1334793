# End to end: real processes (mpiexec, lbm-mini, povstream serve, povray, ffmpeg) over real sockets.
foreach(t stream_4_ranks ranks_identical server_after_solver no_server df3_tool_matches_server cli
    serve_sigint render_interrupt cli_errors movie_frames cellfield_listing10 sphere_rank_border
    render_queue curve)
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
# The preview directory in headless Chromium (real server, ranks, povray); progress on a terminal and off it.
foreach(t preview_page progress)
  add_test(NAME e2e.${t} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${t}.sh $<TARGET_FILE_DIR:povstream>)
  set_tests_properties(e2e.${t} PROPERTIES TIMEOUT 300 PROCESSORS 2 RUN_SERIAL TRUE)
endforeach()
