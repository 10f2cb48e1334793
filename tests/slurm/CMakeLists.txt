# The render farm against a real single-node Slurm cluster (cluster.sh: munged, slurmctld, slurmd as root,
# Debian's slurm-wlm). Without Slurm or root the tests skip (exit 77) and say why.
foreach(t render_slurm deploy_scripts server_processes)
  add_test(NAME slurm.${t} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${t}.sh $<TARGET_FILE_DIR:povstream>)
  set_tests_properties(slurm.${t} PROPERTIES TIMEOUT 600 PROCESSORS 2 RUN_SERIAL TRUE SKIP_RETURN_CODE 77)
endforeach()
