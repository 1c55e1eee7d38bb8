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
add_test(NAME cli.bench_random_class
  COMMAND mpcstudio-headless bench random --random-nx 4 --random-steps 10 --repeats 1
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.bench_random_class PROPERTIES PASS_REGULAR_EXPRESSION "nx4 +active-set +10 +10")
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
# sweep: a short Tumbller horizon sweep prints one row per value and the verdict; a bad key is
# refused with exit code 2 and names the key.
add_test(NAME cli.sweep_horizon
  COMMAND mpcstudio-headless sweep sessions/tumbller_sine.yaml --param controller.horizon --from 15 --to 25 --steps 3
          --set simulation.duration=2 --csv ${CMAKE_CURRENT_BINARY_DIR}/cli_sweep.csv
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.sweep_horizon PROPERTIES PASS_REGULAR_EXPRESSION
  "\n +15 \\| (yes|no ) \\|[^\n]*\n +20 \\| (yes|no ) \\|[^\n]*\n +25 \\| (yes|no ) \\|[^\n]*\n\nlargest value tracked: ")
add_test(NAME cli.sweep_bad_key_exit_code
  COMMAND sh -c "\"$0\" sweep sessions/tumbller_sine.yaml --param controller.horzon --from 1 --to 2 --steps 2; test $? -eq 2"
          $<TARGET_FILE:mpcstudio-headless>
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME cli.sweep_bad_key_names_it
  COMMAND mpcstudio-headless sweep sessions/tumbller_sine.yaml --param controller.horzon --from 1 --to 2 --steps 2
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.sweep_bad_key_names_it PROPERTIES PASS_REGULAR_EXPRESSION "error: controller.horzon: unknown key")
add_test(NAME cli.sweep_bad_set_names_it
  COMMAND mpcstudio-headless sweep sessions/tumbller_sine.yaml --param controller.horizon --from 15 --to 20 --steps 2
          --set simulation.durration=2
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.sweep_bad_set_names_it PROPERTIES PASS_REGULAR_EXPRESSION "error: simulation.durration: unknown key")

# Log replay (sessions/logs/, tests/data/bad_logs/): replay-log and make-log as a user runs them.
add_test(NAME cli.replay_log_tumbller_imu
  COMMAND mpcstudio-headless replay-log sessions/logs/tumbller_imu.csv --session sessions/tumbller_replay.yaml
          --csv ${CMAKE_CURRENT_BINARY_DIR}/replay_tumbller_imu.csv --plot ${CMAKE_CURRENT_BINARY_DIR}/replay_tumbller_imu.png
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.replay_log_tumbller_imu PROPERTIES
  PASS_REGULAR_EXPRESSION "dropped samples 22 \\(missing 0, gated 22\\).*rms diff (0|[0-9.]+e-(0[4-9]|[1-9][0-9])) N")
add_test(NAME cli.make_log
  COMMAND mpcstudio-headless make-log sessions/tumbller_replay.yaml ${CMAKE_CURRENT_BINARY_DIR}/made_log.csv --seed 3 --duration 2
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.make_log PROPERTIES PASS_REGULAR_EXPRESSION "200 samples, seed 3.*corrupted samples")
add_test(NAME cli.replay_log_missing_column_fails
  COMMAND mpcstudio-headless replay-log tests/data/bad_logs/missing_column.csv --session sessions/tumbller_replay.yaml
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.replay_log_missing_column_fails PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.replay_log_missing_column_message
  COMMAND mpcstudio-headless replay-log tests/data/bad_logs/missing_column.csv --session sessions/tumbller_replay.yaml
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.replay_log_missing_column_message PROPERTIES
  PASS_REGULAR_EXPRESSION "missing_column.csv:1: column 'theta_acc' not in the log \\(mapped by estimator.log.measurement\\[1\\]\\)")
add_test(NAME cli.replay_log_nonmonotonic_time_fails
  COMMAND mpcstudio-headless replay-log tests/data/bad_logs/nonmonotonic_time.csv --session sessions/tumbller_replay.yaml
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.replay_log_nonmonotonic_time_fails PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.replay_log_nonmonotonic_time_message
  COMMAND mpcstudio-headless replay-log tests/data/bad_logs/nonmonotonic_time.csv --session sessions/tumbller_replay.yaml
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.replay_log_nonmonotonic_time_message PROPERTIES
  PASS_REGULAR_EXPRESSION "nonmonotonic_time.csv:16: column 1 't': time must increase")
add_test(NAME cli.replay_log_nan_values_counted
  COMMAND mpcstudio-headless replay-log tests/data/bad_logs/nan_values.csv --session sessions/tumbller_replay.yaml
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.replay_log_nan_values_counted PROPERTIES
  PASS_REGULAR_EXPRESSION "dropped samples 4 \\(missing 2, gated 2\\) \\| missing values 3 \\| held inputs 1")
add_test(NAME cli.replay_log_truncated_flagged
  COMMAND mpcstudio-headless replay-log tests/data/bad_logs/truncated.csv --session sessions/tumbller_replay.yaml
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.replay_log_truncated_flagged PROPERTIES PASS_REGULAR_EXPRESSION "truncated last line: yes")

# The dense kernels' variant (engine/src/dense_kernels.cpp): MPCSTUDIO_KERNELS=generic selects the
# generic one, in the engine and as the CLI reports it (scripts/test also runs the suite a second
# time with it).
add_test(NAME kernels.env_selects_generic
  COMMAND mpcstudio_tests "The kernels in use are the ones MPCSTUDIO_KERNELS selects"
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(kernels.env_selects_generic PROPERTIES ENVIRONMENT MPCSTUDIO_KERNELS=generic)
add_test(NAME cli.version_names_kernels
  COMMAND mpcstudio-headless --version
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.version_names_kernels PROPERTIES ENVIRONMENT MPCSTUDIO_KERNELS=generic
  PASS_REGULAR_EXPRESSION "mpcstudio-headless [0-9.]+ \\(dense kernels generic\\)")

# A portable x86-64 build has AVX code only in the dense kernels' avx2 / avx512 variants.
if(NOT MPCSTUDIO_NATIVE AND CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  add_test(NAME build.avx_code_only_in_wide_kernels
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_wide_code.sh $<TARGET_FILE:mpcstudio-headless>)
endif()
