# What `cmake --install build --prefix P` puts in P: the two programs, and the package a solver links.
#
#   P/bin/povstream, P/bin/lbm-mini
#   P/include/povstream/adaptor.h, adaptor.hpp, adaptor/comm.hpp     (the adaptor's public API only)
#   P/include/povstream/walberla.hpp, walberla/mesa_pd.hpp (header-only coupling for waLBerla apps, clients/walberla)
#   P/lib/libpovstream_adaptor.a, plus libpovstream_config.a, libpovstream_proto.a and libpovstream_cell_mask.a, which the static
#       adaptor needs at link time (their headers are internal and not installed)
#   P/lib/cmake/povstream/povstreamConfig.cmake ...                  find_package(povstream) -> povstream::adaptor
#   P/lib/pkgconfig/povstream-adaptor.pc                             pkg-config for a solver's plain Makefile
# and with a Fortran compiler, module povstream (adaptor/fortran) over the C API:
#   P/include/povstream/fortran/povstream.mod, P/lib/libpovstream_fortran.a    povstream::adaptor_fortran
#   P/lib/pkgconfig/povstream-adaptor-fortran.pc
#
# A solver's CMakeLists.txt then needs two lines (tests/install/consumer is such a solver, built by ctest):
#   find_package(povstream REQUIRED)
#   target_link_libraries(my_solver PRIVATE povstream::adaptor)
include(CMakePackageConfigHelpers)
set(POVSTREAM_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/povstream)

# The adaptor is C++ inside: a solver linked by a C or Fortran compiler needs the C++ runtime, which CMake
# adds by itself only when the solver's project enables CXX. The installed targets name it, so a project
# with LANGUAGES C or Fortran links too (and the .pc file below lists it).
set(POVSTREAM_CXX_RUNTIME "")
foreach(lib IN LISTS CMAKE_CXX_IMPLICIT_LINK_LIBRARIES)
  if(NOT lib IN_LIST CMAKE_C_IMPLICIT_LINK_LIBRARIES)
    list(APPEND POVSTREAM_CXX_RUNTIME ${lib})
  endif()
endforeach()
target_link_libraries(povstream_adaptor INTERFACE "$<INSTALL_INTERFACE:${POVSTREAM_CXX_RUNTIME}>")

# POVSTREAM_ADAPTOR_ONLY builds neither program: the install is then the adaptor's package alone.
if(NOT POVSTREAM_ADAPTOR_ONLY)
  install(TARGETS povstream lbm-mini RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(TARGETS povstream_adaptor povstream_config povstream_proto povstream_cell_mask EXPORT povstreamTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
if(TARGET povstream_fortran)
  install(TARGETS povstream_fortran EXPORT povstreamTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  get_target_property(POVSTREAM_FORTRAN_MODULE_DIR povstream_fortran Fortran_MODULE_DIRECTORY)
  install(FILES ${POVSTREAM_FORTRAN_MODULE_DIR}/povstream.mod DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/povstream/fortran)
endif()
install(FILES adaptor/include/povstream/adaptor.h adaptor/include/povstream/adaptor.hpp
              adaptor/include/povstream/walberla.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/povstream)
install(FILES adaptor/include/povstream/adaptor/comm.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/povstream/adaptor)
install(FILES adaptor/include/povstream/walberla/mesa_pd.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/povstream/walberla)
install(EXPORT povstreamTargets NAMESPACE povstream:: DESTINATION ${POVSTREAM_INSTALL_CMAKEDIR})

configure_package_config_file(cmake/povstreamConfig.cmake.in ${PROJECT_BINARY_DIR}/povstreamConfig.cmake
                              INSTALL_DESTINATION ${POVSTREAM_INSTALL_CMAKEDIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/povstreamConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/povstreamConfig.cmake ${PROJECT_BINARY_DIR}/povstreamConfigVersion.cmake
        DESTINATION ${POVSTREAM_INSTALL_CMAKEDIR})

# pkg-config. prefix is ${pcfiledir}-relative, so the files are right for `cmake --install --prefix ANY` and
# for an installed tree moved elsewhere.
function(povstream_pc_path out dir)  # a GNUInstallDirs directory as the .pc file sees it
  if(IS_ABSOLUTE "${dir}")
    set(${out} "${dir}" PARENT_SCOPE)
  else()
    set(${out} "\${prefix}/${dir}" PARENT_SCOPE)
  endif()
endfunction()
if(IS_ABSOLUTE "${CMAKE_INSTALL_LIBDIR}")  # an absolute libdir fixes the tree: prefix is then absolute too
  file(RELATIVE_PATH POVSTREAM_PC_PREFIX "${CMAKE_INSTALL_LIBDIR}/pkgconfig" "${CMAKE_INSTALL_PREFIX}")
else()
  file(RELATIVE_PATH POVSTREAM_PC_PREFIX "/p/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/p")
endif()
string(REGEX REPLACE "/$" "" POVSTREAM_PC_PREFIX "${POVSTREAM_PC_PREFIX}")
povstream_pc_path(POVSTREAM_PC_INCLUDEDIR "${CMAKE_INSTALL_INCLUDEDIR}")
povstream_pc_path(POVSTREAM_PC_LIBDIR "${CMAKE_INSTALL_LIBDIR}")
povstream_pc_path(POVSTREAM_PC_FMODDIR "${CMAKE_INSTALL_INCLUDEDIR}/povstream/fortran")

# The archives' own dependencies: ZeroMQ and Protobuf by their pkg-config names where those exist, else
# the libraries CMake found; then threads and the C++ runtime, which a C or Fortran linker does not add.
find_package(PkgConfig QUIET)
set(POVSTREAM_PC_REQUIRES "")
set(POVSTREAM_PC_LIBS "")
foreach(dep IN ITEMS "libzmq:libzmq" "protobuf:protobuf::libprotobuf")
  string(REPLACE ":" ";" dep "${dep}")
  list(GET dep 0 pc_name)
  list(GET dep 1 dep_target)
  if(PKG_CONFIG_FOUND)
    pkg_check_modules(POVSTREAM_PC_${pc_name} QUIET ${pc_name})
  endif()
  if(POVSTREAM_PC_${pc_name}_FOUND)
    string(APPEND POVSTREAM_PC_REQUIRES " ${pc_name}")
  else()
    get_target_property(location ${dep_target} LOCATION)
    string(APPEND POVSTREAM_PC_LIBS " ${location}")
  endif()
endforeach()
if(CMAKE_THREAD_LIBS_INIT)
  string(APPEND POVSTREAM_PC_LIBS " ${CMAKE_THREAD_LIBS_INIT}")
endif()
foreach(lib IN LISTS POVSTREAM_CXX_RUNTIME)
  string(APPEND POVSTREAM_PC_LIBS " -l${lib}")
endforeach()
string(STRIP "${POVSTREAM_PC_REQUIRES}" POVSTREAM_PC_REQUIRES)
string(STRIP "${POVSTREAM_PC_LIBS}" POVSTREAM_PC_LIBS)
configure_file(cmake/povstream-adaptor.pc.in ${PROJECT_BINARY_DIR}/povstream-adaptor.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/povstream-adaptor.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
if(TARGET povstream_fortran)
  set(POVSTREAM_PC_FORTRAN_COMPILER "${CMAKE_Fortran_COMPILER_ID} ${CMAKE_Fortran_COMPILER_VERSION}")
  configure_file(cmake/povstream-adaptor-fortran.pc.in ${PROJECT_BINARY_DIR}/povstream-adaptor-fortran.pc @ONLY)
  install(FILES ${PROJECT_BINARY_DIR}/povstream-adaptor-fortran.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
endif()
