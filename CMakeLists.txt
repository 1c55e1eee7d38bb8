cmake_minimum_required(VERSION 3.20)
project(mpcstudio VERSION 0.1.0 LANGUAGES C CXX)

option(MPCSTUDIO_BUILD_GUI "Build the interactive GLFW application" ON)
option(MPCSTUDIO_BUILD_TESTS "Build the Catch2 test suite" ON)
option(MPCSTUDIO_WERROR "Treat warnings as errors on project targets (CI: scripts/test turns it on)" OFF)
option(MPCSTUDIO_NATIVE "Compile everything for the building machine's CPU only (-march=native): faster Eigen code, binaries that may not run on another CPU" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Every target gets the same instruction set: Eigen's fixed-size types must agree across objects.
# By default that is the compiler's baseline (x86-64: SSE2), so the binaries run on any CPU of the
# architecture; the solvers' small dense kernels (engine/src/dense_mv.hpp) are compiled in
# AVX2/FMA and AVX-512 variants as well and pick the widest the CPU supports at run time
# (MPCSTUDIO_KERNELS=generic forces the baseline ones). MPCSTUDIO_NATIVE compiles everything,
# Eigen's code included, for the building machine's CPU only.
if(MPCSTUDIO_NATIVE)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native MPCSTUDIO_HAVE_MARCH_NATIVE)
  check_cxx_compiler_flag(-mcpu=native MPCSTUDIO_HAVE_MCPU_NATIVE)
  if(MPCSTUDIO_HAVE_MARCH_NATIVE)
    add_compile_options(-march=native)
  elseif(MPCSTUDIO_HAVE_MCPU_NATIVE)
    add_compile_options(-mcpu=native)
  else()
    message(WARNING "MPCSTUDIO_NATIVE: the compiler takes neither -march=native nor -mcpu=native; building for its default target")
  endif()
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
# Models written by users: equations (GiNaC parses and differentiates them) and MATLAB/Octave
# .mat files (matio).
pkg_check_modules(GINAC REQUIRED IMPORTED_TARGET ginac)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
find_package(OpenGL REQUIRED)

# Warnings for our own targets only.
function(mpcstudio_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow=local)
  if(MPCSTUDIO_NATIVE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # Only with -march=native, where Eigen's AVX/AVX-512 packets are inlined into nearly every
    # file: GCC reports -Warray-bounds inside its own intrinsic headers when Eigen vectorizes
    # 2- and 3-vectors (false positive, GCC bug 106247, still in GCC 13), and GCC 12 reports
    # -W(maybe-)uninitialized on the deliberately self-initialised _mm512_undefined_*() behind
    # many AVX-512 intrinsics (false positive, GCC bug 105593, fixed in GCC 13).
    target_compile_options(${target} PRIVATE -Wno-array-bounds)
    if(CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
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
