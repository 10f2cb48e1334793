# povstream::adaptor_fortran — module povstream (iso_c_binding over the C API), a static library beside the
# adaptor. The .mod is the compiler's own format: a solver uses the Fortran compiler this was built with.
# It needs Fortran 2018's is_contiguous (gfortran 9 or later): an older compiler builds the rest without it.
include(CheckFortranSourceCompiles)
check_fortran_source_compiles("program p
  real, target :: a(2)
  print *, is_contiguous(a)
end program" POVSTREAM_FORTRAN_2018 SRC_EXT F90)
if(NOT POVSTREAM_FORTRAN_2018)
  message(WARNING "povstream: ${CMAKE_Fortran_COMPILER} lacks Fortran 2018's is_contiguous: "
                  "the Fortran module is not built")
  return()
endif()
add_library(povstream_fortran povstream.f90)
add_library(povstream::adaptor_fortran ALIAS povstream_fortran)
set(POVSTREAM_FORTRAN_MODULE_DIR ${CMAKE_CURRENT_BINARY_DIR}/mod)
set_target_properties(povstream_fortran PROPERTIES EXPORT_NAME adaptor_fortran
                                                   Fortran_MODULE_DIRECTORY ${POVSTREAM_FORTRAN_MODULE_DIR})
target_include_directories(povstream_fortran PUBLIC
  $<BUILD_INTERFACE:${POVSTREAM_FORTRAN_MODULE_DIR}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/povstream/fortran>)
target_link_libraries(povstream_fortran PUBLIC povstream_adaptor)
