# povstream::scene — the report's output tree: df3 volumes (quantization, file io, the offline df3 tool)
# and the SDL text (Globals.inc, Cam<N>.pov, the DensField access functions), the VectorField's streamline
# integrator. Depends on povstream::config.
add_library(povstream_scene
  src/atomic_file.cpp
  src/camera_pov.cpp
  src/cellfield_geometry.cpp
  src/cellfield_sdl.cpp
  src/densfield_inc.cpp
  src/df3_io.cpp
  src/df3_tool.cpp
  src/freesurface_sdl.cpp
  src/globals_inc.cpp
  src/objects_sdl.cpp
  src/overlay_sdl.cpp
  src/quantize.cpp
  src/sdl_format.cpp
  src/streamlines.cpp
  src/vectorfield_sdl.cpp)
add_library(povstream::scene ALIAS povstream_scene)
target_include_directories(povstream_scene PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(povstream_scene PUBLIC povstream::config
  PRIVATE povstream::wire_layout  # the objects' shape numbers and names, no more of the wire
          Threads::Threads)       # streamlines on several threads
# The quantizer is the server's hot loop: vectorized kernels (AVX-512/AVX2/baseline picked at run time).
set_source_files_properties(src/quantize.cpp PROPERTIES COMPILE_OPTIONS "-O3;-fno-math-errno")
