# The engine: one static library per room, each linking only the rooms below it
#
#   common → linalg → model → qp → solvers → estimation → control → sim → session → io → bench
#                       └─ models/ (the shipped robots) ─────────────────────┘
#
# A room's public headers are mpc/<room>/*.hpp under <room>/include; its private ones stay in
# <room>/src. Only the include folders of a room and of the rooms it links are on its include
# path, so a header included the wrong way does not build. scripts/room-graph checks the same
# from the sources and prints the graph.
#
# Each room is installed as lib/libmpcstudio_<room>.a with its headers under include/mpc/<room>/
# and exported as MpcStudio::<room> (cmake/MpcStudioInstall.cmake writes the package).

# mpc_add_room(NAME [DEPS room...] [PRIVATE_DEPS target...] [SOURCES file...])
function(mpc_add_room room)
  cmake_parse_arguments(R "" "" "DEPS;PRIVATE_DEPS;SOURCES" ${ARGN})
  file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
  add_library(mpc_${room} STATIC ${_sources} ${R_SOURCES})
  add_library(MpcStudio::${room} ALIAS mpc_${room})
  set_target_properties(mpc_${room} PROPERTIES EXPORT_NAME ${room} OUTPUT_NAME mpcstudio_${room})
  target_include_directories(mpc_${room}
    PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  set(_deps "")
  foreach(d ${R_DEPS})
    list(APPEND _deps mpc_${d})
  endforeach()
  target_link_libraries(mpc_${room} PUBLIC ${_deps} PRIVATE ${R_PRIVATE_DEPS})
  mpcstudio_warnings(mpc_${room})
  set_property(GLOBAL APPEND PROPERTY MPC_ROOMS mpc_${room})
  install(TARGETS mpc_${room} EXPORT MpcStudioTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()

add_subdirectory(common)
add_subdirectory(linalg)
add_subdirectory(model)
add_subdirectory(qp)
add_subdirectory(solvers)
add_subdirectory(estimation)
add_subdirectory(control)
add_subdirectory(sim)
add_subdirectory(session)
add_subdirectory(io)
add_subdirectory(bench)
