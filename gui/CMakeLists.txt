# gui/: panels and plots drawn with Dear ImGui, on ImGui's OpenGL2 backend.
# mpc_gui_core holds every panel plus the OSMesa offscreen backend, so the headless CLI can
# render the same drawing code to PNG without GLFW. The mpcstudio app adds the GLFW window.
find_library(IMGUI_LIB imgui REQUIRED)
find_library(STB_LIB stb REQUIRED)
find_package(Freetype REQUIRED)
find_package(Threads REQUIRED)

file(GLOB MPC_GUI_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp)
add_library(mpc_gui_core STATIC ${MPC_GUI_CORE_SOURCES})
target_include_directories(mpc_gui_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/core)
target_include_directories(mpc_gui_core SYSTEM PUBLIC /usr/include/imgui /usr/include/stb)
target_link_libraries(mpc_gui_core PUBLIC mpc_engine ${IMGUI_LIB} ${STB_LIB} Freetype::Freetype
  PkgConfig::OSMESA OpenGL::GL PRIVATE Threads::Threads)
# The shipped sessions/ are found beside an installed executable (bin/../share/mpcstudio/sessions),
# else next to the executable's build tree, else in this source tree.
target_compile_definitions(mpc_gui_core PRIVATE MPCSTUDIO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MPCSTUDIO_SESSIONS_FROM_BINDIR="${MPCSTUDIO_SESSIONS_FROM_BINDIR}")
mpcstudio_warnings(mpc_gui_core)

if(MPCSTUDIO_BUILD_GUI)
  find_package(glfw3 3.3 REQUIRED)
  add_executable(mpcstudio app/main.cpp app/backend_glfw.cpp)
  target_link_libraries(mpcstudio PRIVATE mpc_gui_core glfw OpenGL::GL)
  mpcstudio_warnings(mpcstudio)
  install(TARGETS mpcstudio RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
