# Not one of waLBerla's apps: povstream's own check that the coupling closes before MPI_Finalize
# (walberla::Environment finalizes in its destructor) when it outlives the Environment.
add_executable(FinalizeOrder FinalizeOrder.cpp)
target_link_libraries(FinalizeOrder PRIVATE walberla::blockforest walberla::core walberla::field povstream::adaptor)
set_target_properties(FinalizeOrder PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
configure_file(finalize.prm ${PROJECT_BINARY_DIR}/bin/finalize.prm COPYONLY)
