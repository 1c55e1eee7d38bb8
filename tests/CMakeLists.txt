find_package(Catch2 2 REQUIRED)
include(Catch)

# Unit and integration tests: one file per engine part (tests/test_<part>.cpp).
file(GLOB MPC_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(mpcstudio_tests main.cpp ${MPC_TEST_SOURCES})
target_link_libraries(mpcstudio_tests PRIVATE mpc_engine mpc_gui_core Catch2::Catch2 nlohmann_json::nlohmann_json)
target_compile_definitions(mpcstudio_tests PRIVATE
  MPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MPC_BINARY_DIR="${PROJECT_BINARY_DIR}"
  MPC_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
mpcstudio_warnings(mpcstudio_tests)
catch_discover_tests(mpcstudio_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})

# Allocation tests: a separate binary that replaces global operator new with a counting one.
file(GLOB MPC_ALLOC_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/alloc/*.cpp)
add_executable(mpcstudio_alloc_tests ${MPC_ALLOC_TEST_SOURCES})
target_link_libraries(mpcstudio_alloc_tests PRIVATE mpc_engine Catch2::Catch2)
target_compile_definitions(mpcstudio_alloc_tests PRIVATE MPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
mpcstudio_warnings(mpcstudio_alloc_tests)
catch_discover_tests(mpcstudio_alloc_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
