cmake_minimum_required(VERSION 3.20)
project(mpcstudio VERSION 0.1.0 LANGUAGES C CXX)

option(MPCSTUDIO_BUILD_GUI "Build the interactive GLFW application" ON)
option(MPCSTUDIO_BUILD_TESTS "Build the Catch2 test suite" ON)
option(MPCSTUDIO_WERROR "Treat warnings as errors on project targets" ON)
option(MPCSTUDIO_NATIVE "Optimise for the building machine's CPU (-march=native: AVX2/FMA or AVX-512 kernels)" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Every target gets the same instruction set: Eigen's fixed-size types must agree across objects.
# The dense solvers (riccati, active-set) run about twice as fast with AVX2/FMA than with the x86-64
# baseline (SSE2); where the CPU has full-width AVX-512 the small dense kernels (engine/src/dense_mv.hpp)
# use eight-double vectors. Turn it off to build binaries that run on any x86-64 machine.
if(MPCSTUDIO_NATIVE)
  add_compile_options(-march=native)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(OpenGL REQUIRED)

# Warnings for our own targets only.
function(mpcstudio_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow=local)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    # GCC 12 reports false -Wrestrict positives inside std::string at -O2/-O3 (GCC bug 105329).
    target_compile_options(${target} PRIVATE -Wno-restrict)
    if(MPCSTUDIO_NATIVE)
      # GCC 12 also reports -Warray-bounds inside its own AVX intrinsic headers when Eigen
      # vectorizes 2- and 3-vectors (false positive, fixed in GCC 13).
      target_compile_options(${target} PRIVATE -Wno-array-bounds)
      # Its AVX-512 intrinsic headers (_mm512_undefined_pd's self-initialisation, reached through
      # Eigen's AVX-512 packets) trip its own -W(maybe-)uninitialized the same way.
      target_compile_options(${target} PRIVATE -Wno-uninitialized -Wno-maybe-uninitialized)
    endif()
  endif()
  if(MPCSTUDIO_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

include(GNUInstallDirs)
add_subdirectory(engine)
add_subdirectory(models)
# The whole engine for the front ends: the top room links every room below it. Installed and
# exported as MpcStudio::engine with every room (cmake/MpcStudioInstall.cmake).
add_library(mpc_engine INTERFACE)
target_link_libraries(mpc_engine INTERFACE mpc_bench)
include(cmake/MpcStudioInstall.cmake)
add_subdirectory(gui)
add_subdirectory(headless)
if(MPCSTUDIO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
