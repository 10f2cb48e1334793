# Not one of waLBerla's apps: povstream's own check of the GhostLayerField kinds the coupling reads in place.
add_executable(FieldKinds FieldKinds.cpp)
target_link_libraries(FieldKinds PRIVATE walberla::blockforest walberla::core walberla::field povstream::adaptor)
set_target_properties(FieldKinds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
configure_file(field_kinds.prm ${PROJECT_BINARY_DIR}/bin/field_kinds.prm COPYONLY)
