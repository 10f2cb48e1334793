# A Fortran solver outside the povstream tree, built against an installed povstream with
# find_package(povstream COMPONENTS Fortran) and povstream::adaptor_fortran (tests/install/run.sh).
#   attach_f: streams from MPI ranks (the twin of consumer/attach.c)
#   layout:   module povstream's bind(C) types against the installed adaptor.h's structs
cmake_minimum_required(VERSION 3.20)
project(povstream_fortran_consumer LANGUAGES C Fortran)

find_package(povstream 0.1 REQUIRED COMPONENTS Fortran)
find_package(MPI REQUIRED COMPONENTS Fortran)

add_executable(attach_f attach.f90)
target_link_libraries(attach_f PRIVATE povstream::adaptor_fortran MPI::MPI_Fortran)

# Members the contract appends to adaptor.h: compared once the header has them.
include(CheckStructHasMember)
include(CheckTypeSize)
set(CMAKE_REQUIRED_LIBRARIES povstream::adaptor)
check_struct_has_member("povstream_frame_stats" objects_rejected "povstream/adaptor.h" POVSTREAM_HAS_OBJECTS_REJECTED
                        LANGUAGE C)
set(CMAKE_EXTRA_INCLUDE_FILES povstream/adaptor.h)
check_type_size("povstream_object" POVSTREAM_OBJECT LANGUAGE C)
add_executable(layout layout.f90 layout.c)
target_link_libraries(layout PRIVATE povstream::adaptor_fortran)
target_compile_definitions(layout PRIVATE $<$<BOOL:${POVSTREAM_HAS_OBJECTS_REJECTED}>:POVSTREAM_HAS_OBJECTS_REJECTED>
                                          $<$<BOOL:${HAVE_POVSTREAM_OBJECT}>:POVSTREAM_HAS_OBJECT>)
