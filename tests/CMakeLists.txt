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

# The command line as a user runs it.
add_test(NAME cli.run_default_session
  COMMAND mpcstudio-headless run sessions/tumbller_sine.yaml --json ${CMAKE_CURRENT_BINARY_DIR}/cli_metrics.json
          --csv ${CMAKE_CURRENT_BINARY_DIR}/cli_trace.csv
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.run_default_session PROPERTIES PASS_REGULAR_EXPRESSION "fallbacks 0 \\| failed solves 0")
add_test(NAME cli.bad_session_is_refused
  COMMAND mpcstudio-headless run ${CMAKE_CURRENT_SOURCE_DIR}/data/bad_horizon.yaml
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.bad_session_is_refused PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.bad_session_names_the_key
  COMMAND mpcstudio-headless run ${CMAKE_CURRENT_SOURCE_DIR}/data/bad_horizon.yaml
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.bad_session_names_the_key PROPERTIES PASS_REGULAR_EXPRESSION "controller.horizon")
add_test(NAME cli.export_c_header
  COMMAND mpcstudio-headless export sessions/tumbller_sine.yaml --format c-header -o ${CMAKE_CURRENT_BINARY_DIR}/tumbller.h
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME cli.bench_runs
  COMMAND mpcstudio-headless bench --horizons 10 --repeats 1
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.bench_runs PROPERTIES PASS_REGULAR_EXPRESSION "solve med")
add_test(NAME cli.bench_qp_dir
  COMMAND mpcstudio-headless bench --qp-dir tests/data/qp_small --repeats 1 --solver admm ipm
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.bench_qp_dir PROPERTIES PASS_REGULAR_EXPRESSION "failures")
add_test(NAME cli.qp_dump
  COMMAND mpcstudio-headless qp-dump sessions/tumbller_sine.yaml ${CMAKE_CURRENT_BINARY_DIR}/qp_dump_tumbller --steps 20
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME cli.testset_small
  COMMAND mpcstudio-headless testset ${PROJECT_SOURCE_DIR}/../shared/qp-testsets/maros_meszaros --filter "^HS(21|35|51|76)$" --solver ipm --eps 1e-6
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.testset_small PROPERTIES PASS_REGULAR_EXPRESSION "4/4")
add_test(NAME cli.bench_estimation
  COMMAND mpcstudio-headless bench estimation
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.bench_estimation PROPERTIES PASS_REGULAR_EXPRESSION "MHE")
