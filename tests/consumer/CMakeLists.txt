# A project that uses the installed engine (scripts/check-install builds it against
# `cmake --install` output): cmake -S tests/consumer -B B -DCMAKE_PREFIX_PATH=<prefix>
cmake_minimum_required(VERSION 3.20)
project(mpcstudio_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(MpcStudio 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE MpcStudio::engine)
target_compile_definitions(consumer PRIVATE SESSIONS_DIR="${MpcStudio_SESSIONS_DIR}")
