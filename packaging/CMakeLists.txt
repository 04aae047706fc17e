# What `cmake --install` and the Debian package ship: the runtime (shared, SONAME from the C
# API's major version, and static), its headers, CMake and pkg-config files, the programs,
# the LCM definitions with their generated C++ and Python types, the Python client, and the
# data files programs read (data_files.hpp finds them under share/hgp).
include(CMakePackageConfigHelpers)
set(HGP_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/hgp)
set(HGP_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/hgp)
set(HGP_INSTALL_PYTHONDIR ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages)

install(TARGETS hgp_runtime_shared hgp_runtime EXPORT hgpTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} NAMELINK_COMPONENT Development
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${PROJECT_SOURCE_DIR}/lib/include/hgp/hgp.h ${PROJECT_SOURCE_DIR}/lib/include/hgp/model_limits.h
              ${PROJECT_SOURCE_DIR}/lib/include/hgp/ut_params.h ${PROJECT_SOURCE_DIR}/lib/include/hgp/clock.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/hgp)
install(EXPORT hgpTargets NAMESPACE hgp:: DESTINATION ${HGP_INSTALL_CMAKEDIR})
configure_package_config_file(hgpConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/hgpConfig.cmake
  INSTALL_DESTINATION ${HGP_INSTALL_CMAKEDIR} PATH_VARS CMAKE_INSTALL_INCLUDEDIR HGP_INSTALL_DATADIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/hgpConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/hgpConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/hgpConfigVersion.cmake
        DESTINATION ${HGP_INSTALL_CMAKEDIR})
# hgp.pc names the prefix it is installed under (--prefix, or /usr in the .deb).
install(CODE "
  set(CMAKE_INSTALL_LIBDIR \"${CMAKE_INSTALL_LIBDIR}\")
  set(CMAKE_INSTALL_INCLUDEDIR \"${CMAKE_INSTALL_INCLUDEDIR}\")
  set(PROJECT_VERSION \"${PROJECT_VERSION}\")
  configure_file(\"${CMAKE_CURRENT_SOURCE_DIR}/hgp.pc.in\" \"${CMAKE_CURRENT_BINARY_DIR}/hgp.pc\" @ONLY)")
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/hgp.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

install(TARGETS hgp-train hgpd hgp-client hgp-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(TARGET hgp-bench)
  install(TARGETS hgp-bench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
file(GLOB HGP_PLOT_SCRIPTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scripts/plot_*.py)
install(FILES ${HGP_PLOT_SCRIPTS} DESTINATION ${HGP_INSTALL_DATADIR}/scripts)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/sim/models/ DESTINATION ${HGP_INSTALL_DATADIR}/models)

install(FILES ${HGP_LCM_FILES} DESTINATION ${HGP_INSTALL_DATADIR}/lcm)
install(DIRECTORY ${HGP_LCM_CPP_DIR}/hgp/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/hgp FILES_MATCHING PATTERN "*.hpp")
install(DIRECTORY ${HGP_LCM_PY_DIR}/hgp/ DESTINATION ${HGP_INSTALL_PYTHONDIR}/hgp FILES_MATCHING PATTERN "*.py")
install(DIRECTORY ${PROJECT_SOURCE_DIR}/python/hgp_client/ DESTINATION ${HGP_INSTALL_PYTHONDIR}/hgp_client
        FILES_MATCHING PATTERN "*.py")
install(DIRECTORY ${PROJECT_SOURCE_DIR}/examples/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples)

# cpack -G DEB: a Debian package; its dependencies are the Debian packages of the shared
# libraries the programs link (dpkg-shlibdeps) and the interpreter the plots and the client use.
set(CPACK_PACKAGE_NAME hgp)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "hgp developers <hgp@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Hybrid GP rollouts for contact-rich robot motion: trainer, runtime, daemon")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "python3, python3-numpy, python3-matplotlib")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "liblcm-dev, libeigen3-dev")
include(CPack)
