# A project that uses the installed engine (scripts/check-install builds it against
# `cmake --install` output): cmake -S tests/consumer -B B -DCMAKE_PREFIX_PATH=<prefix>
cmake_minimum_required(VERSION 3.20)
project(mpcstudio_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(MpcStudio 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE MpcStudio::engine)
target_compile_definitions(consumer PRIVATE SESSIONS_DIR="${MpcStudio_SESSIONS_DIR}")

# Every installed header compiles from the installed tree alone (none includes one that is not
# installed): one source that includes them all.
get_target_property(_include_dir MpcStudio::common INTERFACE_INCLUDE_DIRECTORIES)
file(GLOB_RECURSE _headers RELATIVE ${_include_dir} ${_include_dir}/mpc/*.hpp)
list(TRANSFORM _headers REPLACE "^(.+)$" "#include \"\\1\"")
list(JOIN _headers "\n" _includes)
file(CONFIGURE OUTPUT all_headers.cpp CONTENT "${_includes}\n")
add_library(all_headers OBJECT ${CMAKE_CURRENT_BINARY_DIR}/all_headers.cpp)
target_link_libraries(all_headers PRIVATE MpcStudio::engine)
