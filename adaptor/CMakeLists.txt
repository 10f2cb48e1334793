# povstream::adaptor — linked into every solver rank. Depends on ZeroMQ, Protobuf and MPI only
# (plus povstream's own config parser and wire schema); nothing of POV-Ray, VTK or the server.
add_library(povstream_adaptor
  src/acks.cpp
  src/adaptor.cpp
  src/buffer_pool.cpp
  src/c_api.cpp
  src/cellfield.cpp
  src/comm.cpp
  src/courier.cpp
  src/delivery.cpp
  src/densfield.cpp
  src/extract.cpp
  src/frames.cpp
  src/liveness.cpp
  src/log.cpp
  src/objects.cpp
  src/patch.cpp
  src/resources.cpp
  src/route.cpp
  src/security.cpp
  src/sender.cpp
  src/surface.cpp
  src/vectorfield.cpp
  src/wire.cpp)
add_library(povstream::adaptor ALIAS povstream_adaptor)
set_target_properties(povstream_adaptor PROPERTIES EXPORT_NAME adaptor)
target_include_directories(povstream_adaptor PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(povstream_adaptor
  PUBLIC MPI::MPI_C
  PRIVATE povstream::config povstream::proto povstream::cell_mask cppzmq Threads::Threads)
# The norm of vector fields is the one per-cell computation on the solver's side: let it vectorize.
# No FMA contraction: the AVX2/AVX-512 clones of the norm must give the bits the baseline one gives, so
# a field's df3 does not depend on the CPU of the rank that shipped it.
target_compile_options(povstream_adaptor PRIVATE -O3 -fno-math-errno -ffp-contract=off)

# The adaptor's internal headers (src/), exported deliberately for the tests that test its parts through
# them (extraction, the sender, delivery, the surface band encoder; they link povstream::adaptor beside
# it). Not part of the API: for tests/ only, never installed.
add_library(povstream_adaptor_internal INTERFACE)
add_library(povstream::adaptor_internal ALIAS povstream_adaptor_internal)
target_include_directories(povstream_adaptor_internal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)

if(CMAKE_Fortran_COMPILER_LOADED)
  add_subdirectory(fortran)  # module povstream over the C API -> povstream::adaptor_fortran
endif()
