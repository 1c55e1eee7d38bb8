# The installed library: `cmake --install <build> --prefix P` writes
#   P/lib/libmpcstudio_<room>.a           every room and models/ (static)
#   P/include/mpc/<room>/*.hpp            their public headers, and the generated mpc/common/version.hpp
#   P/lib/cmake/MpcStudio/                MpcStudioConfig.cmake (+ ConfigVersion, Targets)
#   P/bin/mpcstudio, mpcstudio-headless   the front ends (gui/, headless/)
#   P/share/mpcstudio/sessions/           the shipped sessions and logs
# so that a project can `find_package(MpcStudio)` and link MpcStudio::engine (every room) or a
# single room, MpcStudio::<room>. scripts/check-install builds tests/consumer against it.
include(CMakePackageConfigHelpers)

set(MPCSTUDIO_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/MpcStudio)
set(MPCSTUDIO_INSTALL_SESSIONSDIR ${CMAKE_INSTALL_DATADIR}/mpcstudio/sessions)

set_target_properties(mpc_engine PROPERTIES EXPORT_NAME engine)
add_library(MpcStudio::engine ALIAS mpc_engine)
install(TARGETS mpc_engine EXPORT MpcStudioTargets)
install(FILES ${CMAKE_BINARY_DIR}/generated/mpc/common/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/mpc/common)

# Eigen's fixed-size types must have the same layout in the library and in its users, so an
# instruction-set option of this build (MPCSTUDIO_NATIVE) is passed on to them.
get_directory_property(_mpc_arch_options DIRECTORY ${PROJECT_SOURCE_DIR} COMPILE_OPTIONS)
list(FILTER _mpc_arch_options INCLUDE REGEX "^-m(arch|cpu)=")
foreach(_option ${_mpc_arch_options})
  target_compile_options(mpc_common INTERFACE $<INSTALL_INTERFACE:${_option}>)
endforeach()

install(EXPORT MpcStudioTargets NAMESPACE MpcStudio:: DESTINATION ${MPCSTUDIO_INSTALL_CMAKEDIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/MpcStudioConfig.cmake.in
  ${PROJECT_BINARY_DIR}/generated/MpcStudioConfig.cmake
  INSTALL_DESTINATION ${MPCSTUDIO_INSTALL_CMAKEDIR}
  PATH_VARS MPCSTUDIO_INSTALL_SESSIONSDIR)
# 0.x: a new minor version may change the API.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/generated/MpcStudioConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/generated/MpcStudioConfig.cmake
              ${PROJECT_BINARY_DIR}/generated/MpcStudioConfigVersion.cmake
        DESTINATION ${MPCSTUDIO_INSTALL_CMAKEDIR})

install(DIRECTORY ${PROJECT_SOURCE_DIR}/sessions/ DESTINATION ${MPCSTUDIO_INSTALL_SESSIONSDIR})
# Where an installed front end finds the shipped sessions, relative to its own folder
# (gui/core/session_catalog.cpp: find_sessions_dir).
file(RELATIVE_PATH MPCSTUDIO_SESSIONS_FROM_BINDIR ${CMAKE_INSTALL_FULL_BINDIR}
     ${CMAKE_INSTALL_FULL_DATADIR}/mpcstudio/sessions)
