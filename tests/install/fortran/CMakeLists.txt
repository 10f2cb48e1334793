# A Fortran solver outside the povstream tree, built against an installed povstream with
# find_package(povstream COMPONENTS Fortran) and povstream::adaptor_fortran (tests/install/run.sh). Like many
# Fortran solvers it may be built with the MPI wrapper as its compiler (-DCMAKE_Fortran_COMPILER=mpif90),
# which then provides `use mpi`; with a plain compiler, FindMPI does.
#   attach_f: streams from MPI ranks (the twin of consumer/attach.c)
#   layout:   module povstream's bind(C) types against the installed adaptor.h's structs
cmake_minimum_required(VERSION 3.20)
project(povstream_fortran_consumer LANGUAGES C Fortran)

find_package(povstream 0.1 REQUIRED COMPONENTS Fortran)
add_executable(attach_f attach.f90)
target_link_libraries(attach_f PRIVATE povstream::adaptor_fortran)
if(NOT CMAKE_Fortran_COMPILER MATCHES "mpi")
  find_package(MPI REQUIRED COMPONENTS Fortran)
  target_link_libraries(attach_f PRIVATE MPI::MPI_Fortran)
endif()

# Members the contract appends to adaptor.h: compared once the header has them.
include(CheckCSourceCompiles)
set(CMAKE_REQUIRED_LIBRARIES povstream::adaptor)
check_c_source_compiles("#include <povstream/adaptor.h>
int main(void) { povstream_frame_stats s; return (int)sizeof s.objects_rejected; }" POVSTREAM_HAS_OBJECTS_REJECTED)
check_c_source_compiles("#include <povstream/adaptor.h>
int main(void) { return (int)sizeof(povstream_object); }" POVSTREAM_HAS_OBJECT)
check_c_source_compiles("#include <povstream/adaptor.h>
int main(void) { povstream_frame_stats s; return (int)sizeof s.reconnects; }" POVSTREAM_HAS_SERVER_ALIVE)
check_c_source_compiles("#include <povstream/adaptor.h>
int main(void) { povstream_frame_stats s; return (int)sizeof s.redirects; }" POVSTREAM_HAS_REDIRECTS)
add_executable(layout layout.f90 layout.c)
target_link_libraries(layout PRIVATE povstream::adaptor_fortran)
target_compile_definitions(layout PRIVATE $<$<BOOL:${POVSTREAM_HAS_OBJECTS_REJECTED}>:POVSTREAM_HAS_OBJECTS_REJECTED>
                                          $<$<BOOL:${POVSTREAM_HAS_OBJECT}>:POVSTREAM_HAS_OBJECT>
                                          $<$<BOOL:${POVSTREAM_HAS_SERVER_ALIVE}>:POVSTREAM_HAS_SERVER_ALIVE>
                                          $<$<BOOL:${POVSTREAM_HAS_REDIRECTS}>:POVSTREAM_HAS_REDIRECTS>)
