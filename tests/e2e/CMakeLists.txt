# End to end: real processes (mpiexec, lbm-mini, povstream serve, povray, ffmpeg) over real sockets.
foreach(t stream_4_ranks ranks_identical server_after_solver no_server df3_tool_matches_server cli
    serve_sigint render_interrupt cli_errors movie_frames cellfield_listing10)
  add_test(NAME e2e.${t} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${t}.sh $<TARGET_FILE_DIR:povstream>)
  set_tests_properties(e2e.${t} PROPERTIES TIMEOUT 300 PROCESSORS 2 RUN_SERIAL TRUE
    ENVIRONMENT "POVSTREAM_SHARED_DIR=${POVSTREAM_SHARED_DIR}")
endforeach()
