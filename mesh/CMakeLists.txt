# povstream::mesh — marching cubes on cell-centred samples into one welded, closed mesh, and its mesh2 text.
# Standard library only: the server's FreeSurface stage and `povstream mesh` link it.
add_library(povstream_mesh
  src/case_table.cpp      # the 256 cases, built from the face rule at first use
  src/marching_cubes.cpp  # extract: classification, edge vertices, welding, normals
  src/mesh2_sdl.cpp       # POV-Ray mesh2 text
  src/simplify.cpp        # quadric edge collapse within a distance bound
)
add_library(povstream::mesh ALIAS povstream_mesh)
set_target_properties(povstream_mesh PROPERTIES EXPORT_NAME mesh)
target_include_directories(povstream_mesh
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_features(povstream_mesh PUBLIC cxx_std_17)
target_link_libraries(povstream_mesh PRIVATE Threads::Threads)
