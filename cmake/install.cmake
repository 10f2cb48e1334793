# What `cmake --install build --prefix P` puts in P: the two programs, and the package a solver links.
#
#   P/bin/povstream, P/bin/lbm-mini
#   P/include/povstream/adaptor.h, adaptor.hpp, adaptor/comm.hpp     (the adaptor's public API only)
#   P/lib/libpovstream_adaptor.a, plus libpovstream_config.a, libpovstream_proto.a and libpovstream_cell_mask.a, which the static
#       adaptor needs at link time (their headers are internal and not installed)
#   P/lib/cmake/povstream/povstreamConfig.cmake ...                  find_package(povstream) -> povstream::adaptor
#
# A solver's CMakeLists.txt then needs two lines (tests/install/consumer is such a solver, built by ctest):
#   find_package(povstream REQUIRED)
#   target_link_libraries(my_solver PRIVATE povstream::adaptor)
include(CMakePackageConfigHelpers)
set(POVSTREAM_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/povstream)

# POVSTREAM_ADAPTOR_ONLY builds neither program: the install is then the adaptor's package alone.
if(NOT POVSTREAM_ADAPTOR_ONLY)
  install(TARGETS povstream lbm-mini RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(TARGETS povstream_adaptor povstream_config povstream_proto povstream_cell_mask EXPORT povstreamTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES adaptor/include/povstream/adaptor.h adaptor/include/povstream/adaptor.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/povstream)
install(FILES adaptor/include/povstream/adaptor/comm.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/povstream/adaptor)
install(EXPORT povstreamTargets NAMESPACE povstream:: DESTINATION ${POVSTREAM_INSTALL_CMAKEDIR})

configure_package_config_file(cmake/povstreamConfig.cmake.in ${PROJECT_BINARY_DIR}/povstreamConfig.cmake
                              INSTALL_DESTINATION ${POVSTREAM_INSTALL_CMAKEDIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/povstreamConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/povstreamConfig.cmake ${PROJECT_BINARY_DIR}/povstreamConfigVersion.cmake
        DESTINATION ${POVSTREAM_INSTALL_CMAKEDIR})
