find_package(Catch2 2 REQUIRED)
include(Catch)

# Unit and integration tests: one file per engine part (tests/test_<part>.cpp).
file(GLOB MPC_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(mpcstudio_tests main.cpp ${MPC_TEST_SOURCES})
target_link_libraries(mpcstudio_tests PRIVATE mpc_engine mpc_gui_core Catch2::Catch2 nlohmann_json::nlohmann_json)
target_compile_definitions(mpcstudio_tests PRIVATE
  MPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MPC_BINARY_DIR="${PROJECT_BINARY_DIR}"
  MPC_C_COMPILER="${CMAKE_C_COMPILER}")
mpcstudio_warnings(mpcstudio_tests)
catch_discover_tests(mpcstudio_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})

# Allocation tests: a separate binary that replaces global operator new with a counting one.
file(GLOB MPC_ALLOC_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/alloc/*.cpp)
add_executable(mpcstudio_alloc_tests ${MPC_ALLOC_TEST_SOURCES})
target_link_libraries(mpcstudio_alloc_tests PRIVATE mpc_engine Catch2::Catch2)
target_compile_definitions(mpcstudio_alloc_tests PRIVATE MPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
mpcstudio_warnings(mpcstudio_alloc_tests)
catch_discover_tests(mpcstudio_alloc_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})

# The command line as a user runs it. Each test runs tests/cli_check.cmake, which requires the
# exit code (EXIT, default 0; 2 for bad input), every MATCH regex on stdout + stderr, none of the
# FORBID ones, and FILE_MATCH regexes on files the command writes (see the script's header).
function(mpc_cli_test name)
  add_test(NAME ${name}
    COMMAND ${CMAKE_COMMAND} -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_check.cmake -- ${ARGN}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endfunction()
set(CLI $<TARGET_FILE:mpcstudio-headless>)
set(OUT ${CMAKE_CURRENT_BINARY_DIR})
# A number as printf's %f / %g / %e write it (no groups: CMake's regexes allow only nine).
set(NUM "-?[0-9][0-9.e+-]*")

mpc_cli_test(cli.run_default_session
  MATCH "Tumbller sine tracking \\(sessions/tumbller_sine.yaml\\): [1-9][0-9]* steps of 0.01 s, N = 20"
  MATCH "fallbacks 0 \\| failed solves 0"
  FILE_MATCH ${OUT}/cli_metrics.json "\"failed_solves\": 0"
  FILE_MATCH ${OUT}/cli_trace.csv "^t,"
  RUN ${CLI} run sessions/tumbller_sine.yaml --json ${OUT}/cli_metrics.json --csv ${OUT}/cli_trace.csv)
# run --plans: one row per (step, stage) of the listed steps, the inputs empty on the last stage;
# --json carries step 0's plan; a bad --plan-steps names the option and the valid range.
mpc_cli_test(cli.run_plans
  MATCH "plans: [^\n]*cli_plans.csv \\(2 steps\\)"
  FILE_MATCH ${OUT}/cli_plans.csv "^step,t,stage,t_stage,p,v,u\n0,0,0,0,${NUM},${NUM},${NUM}\n0,0,1,0.05,"
  FILE_MATCH ${OUT}/cli_plans.csv "\n0,0,20,1,${NUM},${NUM},\n10,0.5,0,0.5,${NUM},${NUM},${NUM}\n"
  FILE_MATCH ${OUT}/cli_plans.csv "\n10,0.5,20,1.5,${NUM},${NUM},\n$"
  FILE_MATCH ${OUT}/cli_plan_metrics.json "\"plan\": {\n +\"step\": 0,\n +\"t\": 0.0,\n +\"dt\": 0.05,\n +\"states\": "
  FILE_MATCH ${OUT}/cli_plan_metrics.json "\"state_names\": \\[\n +\"p\",\n +\"v\"\n +\\],\n +\"input_names\": \\[\n +\"u\"\n +\\]"
  RUN ${CLI} run tests/data/linear_double_integrator.yaml --quiet --plans ${OUT}/cli_plans.csv --plan-steps 0,10
          --json ${OUT}/cli_plan_metrics.json)
mpc_cli_test(cli.run_plans_every_step
  MATCH "plans: [^\n]*cli_plans_all.csv \\(every step\\)"
  FILE_MATCH ${OUT}/cli_plans_all.csv "^step,t,stage,t_stage,x,x_dot,theta,theta_dot,F\n"
  FILE_MATCH ${OUT}/cli_plans_all.csv "\n999,9.99,20,10.19[0-9]*,${NUM},${NUM},${NUM},${NUM},\n$"
  RUN ${CLI} run sessions/tumbller_sine.yaml --quiet --plans ${OUT}/cli_plans_all.csv)
mpc_cli_test(cli.run_plan_steps_not_a_number
  EXIT 2
  MATCH "error: --plan-steps: expected comma-separated control steps in 0..199 \\(the run has 200 control steps\\), got 'x'"
  RUN ${CLI} run tests/data/linear_double_integrator.yaml --quiet --plans ${OUT}/cli_plans_bad.csv --plan-steps 0,x)
mpc_cli_test(cli.run_plan_steps_out_of_range
  EXIT 2
  MATCH "error: --plan-steps: step 1000 is out of range. expected 0..999"
  RUN ${CLI} run sessions/tumbller_sine.yaml --quiet --plans ${OUT}/cli_plans_bad.csv --plan-steps 0,1000)
# check: the report of a model and its tuning. The Tumbller: four modes (one unstable), rank 4 of
# 4, no warning; a linear session written as matrices with three findings: a mode no input
# reaches, a mode fast for dt, a step past a state bound.
mpc_cli_test(cli.check_tumbller
  MATCH "\nmodes\n +continuous λ \\[1/s\\] +sampled λ_d +\\|λ_d\\| +on\n"
  MATCH "\n  14.98 +1.162 +1.162 +unstable +theta_dot, theta\n  0 +1 +1 +marginal +x\n  -0.01242 +0.9999 +0.9999 +x\n  -14.98 +0.8609 +0.8609 +theta_dot, theta\ncontrollability"
  MATCH "controllability rank of \\(A_d, B_d\\): 4 of 4\n"
  MATCH "observability rank of \\(A_d, C\\), measured x, x_dot, theta, theta_dot: 4 of 4\n"
  MATCH "unconstrained closed-loop spectral radius at N = 20: 0.97"
  MATCH "steady states: 1000 reference samples[^\n]*. inputs F in \\[0, 0\\] N\n"
  MATCH "findings \\(0 warnings\\):"
  FORBID "\n  warning "
  FILE_MATCH ${OUT}/cli_check_tumbller.json "\"controllability_rank\": 4,"
  FILE_MATCH ${OUT}/cli_check_tumbller.json "\"warnings\": 0,"
  RUN ${CLI} check sessions/tumbller_sine.yaml --json ${OUT}/cli_check_tumbller.json)
mpc_cli_test(cli.check_linear_findings
  MATCH "Check findings: model cart_with_heater \\(linear, zoh at dt = 0.02 s\\), N = 30, 3 states, 1 input"
  MATCH "controllability rank of \\(A_d, B_d\\): 2 of 3\n"
  MATCH "findings \\(3 warnings\\):"
  MATCH "warning \\[controllability\\] \\(A_d, B_d\\) has rank 2 of 3: no input moves λ_d = 0.3679 on T"
  MATCH "warning \\[sampling\\] fastest mode \\|λ\\| = 50 1/s \\(T\\), dt = 0.02 s: dt·\\|λ\\| = 1 > 0.5: ZOH is exact"
  MATCH "warning \\[steady_state\\] at t = 1 s the reference's rest point needs state p = 2 m, above its bound 1.5 m"
  RUN ${CLI} check tests/data/linear_check_problems.yaml)
mpc_cli_test(cli.check_bad_session_is_refused
  EXIT 2
  MATCH "error: controller.horizon: expected an integer >= 1, got 0"
  RUN ${CLI} check tests/data/bad_horizon.yaml)
# new: a template session that runs as written; an existing file is kept unless --force.
mpc_cli_test(cli.new_linear
  MATCH "wrote [^\n]*cli_new_linear.yaml \\(linear, 3 states, 2 inputs\\)"
  FILE_MATCH ${OUT}/cli_new_linear.yaml "\n  kind: linear +# "
  FILE_MATCH ${OUT}/cli_new_linear.yaml "\n  A: +# [^\n]*\n    - \\[0, 1, 0\\] +# p1' = v1\n    - \\[0, 0, 0\\] +# v1' = u1\n"
  RUN ${CLI} new --linear --states 3 --inputs 2 -o ${OUT}/cli_new_linear.yaml --force)
mpc_cli_test(cli.new_linear_runs
  MATCH "My robot \\([^\n]*cli_new_linear.yaml\\): 200 steps of 0.05 s, N = 25, solver ipm"
  MATCH "fallbacks 0 \\| failed solves 0"
  RUN ${CLI} run ${OUT}/cli_new_linear.yaml)
set_tests_properties(cli.new_linear PROPERTIES FIXTURES_SETUP new_linear)
mpc_cli_test(cli.new_nonlinear_to_stdout
  MATCH "\n  kind: nonlinear +# "
  MATCH "\n    omega1: \"-g/l\\*sin\\(theta1\\) \\+ \\(-b\\*omega1 \\+ u1\\)/\\(m\\*l\\^2\\)\" +# "
  RUN ${CLI} new --nonlinear --states 2 --inputs 1 -o -)
mpc_cli_test(cli.new_keeps_an_existing_file
  EXIT 2
  MATCH "error: -o: [^\n]*cli_new_linear.yaml exists. choose another file or pass --force to overwrite it"
  RUN ${CLI} new --nonlinear --states 2 --inputs 1 -o ${OUT}/cli_new_linear.yaml)
set_tests_properties(cli.new_linear_runs cli.new_keeps_an_existing_file PROPERTIES FIXTURES_REQUIRED new_linear)
mpc_cli_test(cli.bad_session_is_refused
  EXIT 2
  MATCH "error: controller.horizon: expected an integer >= 1, got 0 \\(tests/data/bad_horizon.yaml, line 11"
  RUN ${CLI} run tests/data/bad_horizon.yaml)
mpc_cli_test(cli.export_c_header
  MATCH "wrote [^\n]*tumbller.h \\(c-header\\)"
  FILE_MATCH ${OUT}/tumbller.h "#define MPC_NX 4\n"
  FILE_MATCH ${OUT}/tumbller.h "#define MPC_NU 1\n"
  FILE_MATCH ${OUT}/tumbller.h "#define MPC_N 20\n"
  RUN ${CLI} export sessions/tumbller_sine.yaml --format c-header -o ${OUT}/tumbller.h)
# bench (suite all) with small sizes: the Table II cases at N = 10, the random class at nx 4 and a
# session's closed loop. Every replay row: no failed step and every step within the solver's
# accuracy goal ('fail' and 'inacc' 0; whether a timing goal is met depends on the machine); the
# six rows with a goal counted; the session's whole-run row without failed solves.
set(STATS " +${NUM} +${NUM} +${NUM} +${NUM} +${NUM} +[0-9]+ +[0-9]+ +0 +${NUM} +0 ")
set(BENCH_RUNS_CHECKS "")
foreach(solver admm ipm riccati active-set)
  list(APPEND BENCH_RUNS_CHECKS
    MATCH "\ndrone +${solver} +10 +[1-9][0-9]*${STATS}"
    MATCH "\ntumbller +${solver} +10 +[1-9][0-9]*${STATS}"
    MATCH "\nnx4 +${solver} +10 +5${STATS}")
endforeach()
mpc_cli_test(cli.bench_runs
  ${BENCH_RUNS_CHECKS}
  MATCH "\ngoals: [0-9]+ met, [0-9]+ not met \\(of 6 rows with a goal\\)"
  MATCH "\ntumbller_sine +[a-z-]+ +20 +[1-9][0-9]* +${NUM} +${NUM} +${NUM} +${NUM} +[0-9]+ +[0-9]+ +0\n"
  RUN ${CLI} bench --horizons 10 --repeats 1 --random-nx 4 --random-steps 5 --session sessions/tumbller_sine.yaml)
# bench --qp-dir: the sequence's sizes, and a row per solver with at least one iteration per
# step and no failed step (the exit code is 3 when a step fails).
mpc_cli_test(cli.bench_qp_dir
  MATCH "\\(double_integrator_N3\\): n = 11, m = 17, nnz\\(P upper\\) = 11, nnz\\(A\\) = 32, 3 steps, 1 repeats"
  MATCH "\nadmm +${NUM} +${NUM} +${NUM} +${NUM} +[1-9][0-9]* +[1-9][0-9]* +0\n"
  MATCH "\nipm +${NUM} +${NUM} +${NUM} +${NUM} +[1-9][0-9]* +[1-9][0-9]* +0\n"
  FORBID "solved inaccurate|setup:"
  RUN ${CLI} bench --qp-dir tests/data/qp_small --repeats 1 --solver admm ipm)
# bench random: the class at nx 4, 10 steps, a row per solver without failures or inaccurate steps.
mpc_cli_test(cli.bench_random_class
  MATCH "random[^\n]*: n [0-9]+, m [0-9]+, 10 steps"
  MATCH "\nnx4 +admm +10 +10${STATS}"
  MATCH "\nnx4 +ipm +10 +10${STATS}"
  MATCH "\nnx4 +riccati +10 +10${STATS}"
  MATCH "\nnx4 +active-set +10 +10${STATS}"
  RUN ${CLI} bench random --random-nx 4 --random-steps 10 --repeats 1)
mpc_cli_test(cli.qp_dump
  MATCH "qp-dump: sessions/tumbller_sine.yaml -> [^\n]*: 20 steps, n = [1-9][0-9]*, m = [1-9][0-9]*"
  FILE_MATCH ${OUT}/qp_dump_tumbller/meta.txt "steps = 20\n"
  FILE_MATCH ${OUT}/qp_dump_tumbller/q.mtx "\n[1-9][0-9]* 20\n"
  RUN ${CLI} qp-dump sessions/tumbller_sine.yaml ${OUT}/qp_dump_tumbller --steps 20)
# testset on the committed Maros-Meszaros problems: all four solved to 1e-6 at their known
# optima (tests/data/maros_meszaros/optima.csv), and OSQP's baseline rows of the same four.
mpc_cli_test(cli.testset_small
  MATCH "testset: tests/data/maros_meszaros: 4 problems matching"
  MATCH "\nHS21 +2 +3 +ipm +1e-06 +solved +[1-9][0-9]* +${NUM} +-99.9(6|59999)[0-9]* [^\n]* yes\n"
  MATCH "\nHS35 +3 +4 +ipm +1e-06 +solved +[1-9][0-9]* +${NUM} +0.1111(1|0999)[0-9]* [^\n]* yes\n"
  MATCH "\nHS51 +5 +8 +ipm +1e-06 +solved +[1-9][0-9]* +${NUM} +(-?[0-9.]+e-(0[7-9]|[1-9][0-9])|0) [^\n]* yes\n"
  MATCH "\nHS76 +4 +7 +ipm +1e-06 +solved +[1-9][0-9]* +${NUM} +-4.6818(18|17)[0-9]* [^\n]* yes\n"
  MATCH "\nipm +1e-06 +4/4 +100.0% +4 +0 +0 +0 +0 +0 +0 "
  MATCH "OSQP 1.0.0 baseline at eps_abs = eps_rel = 1e-06 on these 4 problems"
  RUN ${CLI} testset tests/data/maros_meszaros --filter "^HS(21|35|51|76)$" --solver ipm --eps 1e-6 --verbose)
# testset on a folder with one good and two bad problems (tests/data/testset_bad/README.md):
# the good one solved, each bad one a row naming its file and line, the summary counting them
# as failures, exit 3.
mpc_cli_test(cli.testset_failed_to_load
  EXIT 3
  MATCH "testset: tests/data/testset_bad: 3 problems,"
  MATCH "\nHS21 +2 +3 +ipm +1e-06 +solved +[1-9][0-9]* [^\n]* yes\n"
  MATCH "\nbad_nnz +failed to load: tests/data/testset_bad/bad_nnz/P.mtx:4: size line: 99999999999999 entries do not fit in 2 x 2\n"
  MATCH "\nbad_size_line failed to load: tests/data/testset_bad/bad_size_line/A.mtx:4: size line: expected 'rows columns ...', got '3 two 4'\n"
  MATCH "\nipm +1e-06 +1/3 +33.3% +1 +0 +0 +0 +0 +0 +0 +2 "
  MATCH "\n2 of 3 problems failed to load.\n"
  RUN ${CLI} testset tests/data/testset_bad --solver ipm --eps 1e-6 --verbose)
# bench --qp-dir on a sequence whose step 2 is infeasible: every step run, the failed one
# counted, exit 3; on one whose step 2 has l > u: the folder is refused (exit 2) naming the file,
# column and row (tests/data/qp_bad_steps/README.md).
mpc_cli_test(cli.bench_qp_dir_infeasible_step
  EXIT 3
  MATCH "\\(infeasible_step\\): n = 1, m = 2, nnz\\(P upper\\) = 1, nnz\\(A\\) = 2, 3 steps, 1 repeats"
  MATCH "\nadmm +${NUM} +${NUM} +${NUM} +${NUM} +[0-9]+ +[0-9]+ +1\n"
  MATCH "\nipm +${NUM} +${NUM} +${NUM} +${NUM} +[0-9]+ +[0-9]+ +1\n"
  RUN ${CLI} bench --qp-dir tests/data/qp_bad_steps/infeasible_step --repeats 1 --solver admm ipm)
mpc_cli_test(cli.bench_qp_dir_crossed_bounds
  EXIT 2
  MATCH "error: tests/data/qp_bad_steps/crossed_bounds/l.mtx: column 2, row 2: l = 3 exceeds u = 1\n"
  FORBID "\nadmm "
  RUN ${CLI} bench --qp-dir tests/data/qp_bad_steps/crossed_bounds --repeats 1 --solver admm)
# bench estimation: Figure 3 (the tilt KF beats the complementary filter: KF/CF below 1 at every
# noise level) and Table III (MHE at horizons 6, 8, 10 with 33, 43, 53 variables, no failed
# solve; mean position errors below 0.05 m, half the measurement noise, for them and the
# kinematic KF; the robot ends within 0.1 m of its goal).
set(TILT " +0.[0-9]+ +0.[0-9]+ +0.[0-9][0-9]\n")
set(T3 " +0.0[0-4][0-9]+ +0.0[0-4][0-9]+ +[0-9]+.[0-9]+ +[0-9]+.[0-9]")
mpc_cli_test(cli.bench_estimation
  MATCH "\n +0.020${TILT} +0.050${TILT} +0.100${TILT} +0.200${TILT}"
  MATCH "final distance to goal 0.0[0-9]+ m\n"
  MATCH "\nMHE +6 +33${T3} +[1-9][0-9]* +0\n"
  MATCH "\nMHE +8 +43${T3} +[1-9][0-9]* +0\n"
  MATCH "\nMHE +10 +53${T3} +[1-9][0-9]* +0\n"
  MATCH "\nKKF +[0-9]+ +6${T3} +[0-9]+ +0\n"
  RUN ${CLI} bench estimation)
# sweep: a short Tumbller horizon sweep prints one row per value and the verdict; a bad key is
# refused with exit code 2 and names the key.
mpc_cli_test(cli.sweep_horizon
  MATCH "\n +15 \\| (yes|no ) \\|[^\n]*\n +20 \\| (yes|no ) \\|[^\n]*\n +25 \\| (yes|no ) \\|[^\n]*\n\nlargest value tracked: "
  FILE_MATCH ${OUT}/cli_sweep.csv "\n15,[^\n]*\n20,[^\n]*\n25,"
  RUN ${CLI} sweep sessions/tumbller_sine.yaml --param controller.horizon --from 15 --to 25 --steps 3
          --set simulation.duration=2 --csv ${OUT}/cli_sweep.csv)
mpc_cli_test(cli.sweep_bad_key_is_refused
  EXIT 2
  MATCH "error: controller.horzon: unknown key"
  RUN ${CLI} sweep sessions/tumbller_sine.yaml --param controller.horzon --from 1 --to 2 --steps 2)
mpc_cli_test(cli.sweep_bad_set_is_refused
  EXIT 2
  MATCH "error: simulation.durration: unknown key"
  RUN ${CLI} sweep sessions/tumbller_sine.yaml --param controller.horizon --from 15 --to 20 --steps 2
          --set simulation.durration=2)

# Log replay (sessions/logs/, tests/data/bad_logs/): replay-log and make-log as a user runs them.
mpc_cli_test(cli.replay_log_tumbller_imu
  MATCH "dropped samples 22 \\(missing 0, gated 22\\)"
  MATCH "rms diff (0|[0-9.]+e-(0[4-9]|[1-9][0-9])) N"
  MATCH "mpc fallbacks 0\n"
  FILE_MATCH ${OUT}/replay_tumbller_imu.csv "^t,"
  RUN ${CLI} replay-log sessions/logs/tumbller_imu.csv --session sessions/tumbller_replay.yaml
          --csv ${OUT}/replay_tumbller_imu.csv --plot ${OUT}/replay_tumbller_imu.png)
mpc_cli_test(cli.make_log
  MATCH "200 samples, seed 3"
  MATCH "\ncorrupted samples [0-9]+"
  FILE_MATCH ${OUT}/made_log.csv "^t,"
  RUN ${CLI} make-log sessions/tumbller_replay.yaml ${OUT}/made_log.csv --seed 3 --duration 2)
mpc_cli_test(cli.replay_log_missing_column_is_refused
  EXIT 2
  MATCH "missing_column.csv:1: column 'theta_acc' not in the log \\(mapped by estimator.log.measurement\\[1\\]\\)"
  RUN ${CLI} replay-log tests/data/bad_logs/missing_column.csv --session sessions/tumbller_replay.yaml)
mpc_cli_test(cli.replay_log_nonmonotonic_time_is_refused
  EXIT 2
  MATCH "nonmonotonic_time.csv:16: column 1 't': time must increase"
  RUN ${CLI} replay-log tests/data/bad_logs/nonmonotonic_time.csv --session sessions/tumbller_replay.yaml)
mpc_cli_test(cli.replay_log_nan_values_counted
  MATCH "dropped samples 4 \\(missing 2, gated 2\\) \\| missing values 3 \\| held inputs 1"
  RUN ${CLI} replay-log tests/data/bad_logs/nan_values.csv --session sessions/tumbller_replay.yaml)
mpc_cli_test(cli.replay_log_truncated_flagged
  MATCH "truncated last line: yes"
  RUN ${CLI} replay-log tests/data/bad_logs/truncated.csv --session sessions/tumbller_replay.yaml)

# The engine's rooms: this tree's includes follow the declared links, and the checker refuses a
# tree whose lower room includes an upper room's header.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
mpc_cli_test(rooms.graph_follows_the_links
  MATCH "\n +0 +common +<- -\n"
  MATCH "\n +[0-9]+ +bench +<- io\n"
  FORBID "room-graph:"
  RUN ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/room-graph)
mpc_cli_test(rooms.wrong_way_include_is_refused
  EXIT 1
  MATCH "engine/low/src/low.cpp: includes mpc/high/ but low does not link high"
  RUN ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/room-graph --root ${CMAKE_CURRENT_SOURCE_DIR}/data/room_graph_wrong_way)

# The dense kernels' variant (engine/linalg/src/dense_kernels.cpp): MPCSTUDIO_KERNELS=generic
# selects the generic one, in the engine and as the CLI reports it (scripts/test also runs the
# suite a second time with it).
add_test(NAME kernels.env_selects_generic
  COMMAND mpcstudio_tests "The kernels in use are the ones MPCSTUDIO_KERNELS selects"
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(kernels.env_selects_generic PROPERTIES ENVIRONMENT MPCSTUDIO_KERNELS=generic)
mpc_cli_test(cli.version_names_kernels
  MATCH "mpcstudio-headless [0-9.]+ \\(dense kernels generic\\)"
  RUN ${CLI} --version)
set_tests_properties(cli.version_names_kernels PROPERTIES ENVIRONMENT MPCSTUDIO_KERNELS=generic)

# A portable x86-64 build has AVX code only in the dense kernels' avx2 / avx512 variants.
if(NOT MPCSTUDIO_NATIVE AND CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  add_test(NAME build.avx_code_only_in_wide_kernels
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_wide_code.sh $<TARGET_FILE:mpcstudio-headless>)
endif()

# Models written in sessions: bad input names the key and the fix (exit 2); exports name the
# model's kind and discretization; the equation-written Tumbller integrates the same states as
# the compiled one (bench plants: the content, not the times).
mpc_cli_test(cli.user_model_nonsquare_A
  EXIT 2
  MATCH "model.A: expected a square matrix \\(one row and one column per state\\), got 2x3 \\(tests/data/user_models/nonsquare_A.yaml, line 4"
  RUN ${CLI} run tests/data/user_models/nonsquare_A.yaml)
mpc_cli_test(cli.user_model_unknown_symbol
  EXIT 2
  MATCH "model.dynamics.omega: [^\n]*thta"
  MATCH "theta"
  RUN ${CLI} run tests/data/user_models/unknown_symbol.yaml)
mpc_cli_test(cli.user_model_nan_in_file
  EXIT 2
  MATCH "model.A: [^\n]*nan_A.csv[^\n]*nan"
  RUN ${CLI} run tests/data/user_models/nan_matrix.yaml)
mpc_cli_test(cli.export_user_model
  FILE_MATCH ${OUT}/arm2.json "\"model_kind\": \"nonlinear\""
  FILE_MATCH ${OUT}/arm2.json "\"discretization\": \"zoh\""
  FILE_MATCH ${OUT}/arm2.json "\"u_op\": "
  RUN ${CLI} export sessions/arm2_equations.yaml --format json -o ${OUT}/arm2.json)
mpc_cli_test(cli.export_user_model_c_header
  FILE_MATCH ${OUT}/drone6.h "#define MPC_MODEL_KIND \"linear\""
  FILE_MATCH ${OUT}/drone6.h "#define MPC_DISCRETIZATION \"euler\""
  FILE_MATCH ${OUT}/drone6.h "mpc_u_op\\[MPC_NU\\] = {-0.5, 0.0, 9.81, 9.81, 0.5}"
  RUN ${CLI} export sessions/drone6_euler.yaml --format c-header -o ${OUT}/drone6.h)
mpc_cli_test(cli.bench_plants
  MATCH "tumbller_sine +plant +${NUM} +${NUM} +${NUM} +[0-9.]+e-(1[0-9]|0[7-9])"
  MATCH "tumbller_sine +closed loop +${NUM} +${NUM} +${NUM}"
  RUN ${CLI} bench plants --repeats 1)
# Every solver runs the shipped user-model examples' closed loops without a failed solve
# (the last column of each row is the number of failed steps).
set(USER_MODEL_EXAMPLES dc_motor_servo dc_motor_mat drone6_euler arm2_equations tumbller_equations)
set(USER_MODEL_BENCH_CHECKS "")
set(USER_MODEL_BENCH_SESSIONS "")
foreach(example ${USER_MODEL_EXAMPLES})
  list(APPEND USER_MODEL_BENCH_SESSIONS sessions/${example}.yaml)
  foreach(solver admm ipm riccati active-set)
    list(APPEND USER_MODEL_BENCH_CHECKS MATCH "\n${example} +${solver} +[0-9]+ +[1-9][0-9]* [^\n]* 0\n")
  endforeach()
endforeach()
mpc_cli_test(cli.bench_user_model_examples_every_solver
  ${USER_MODEL_BENCH_CHECKS}
  RUN ${CLI} bench sessions --repeats 1 --solver admm ipm riccati active-set --session ${USER_MODEL_BENCH_SESSIONS})
# Inspecting a store never creates one: a mistyped name is an error, and no file appears.
mpc_cli_test(cli.sessions_list_missing_store
  EXIT 2
  MATCH "store [^\n]*missing_store.db: no such store"
  RUN ${CLI} sessions list --store ${OUT}/missing_store.db)

# Exit codes a script can trust (README "Limits and exit codes"): a run whose controller failed
# exits 3 and says why; one output may go to stdout; a command-line mistake exits 2.
mpc_cli_test(cli.run_failed_exits_3
  EXIT 3
  MATCH "error: the run failed: [0-9]+ of 1000 solves failed \\([0-9]+ steps used the fallback input\\)\n"
  MATCH "error: the run failed: the state diverged: [|][a-z_]+[|] reached ${NUM} at t = ${NUM} s, over 1e[+]06 times its scale"
  MATCH "FAILED: [0-9]+ of 1000 solves failed"
  FILE_MATCH ${OUT}/cli_failed.json "\"failures\": \\[\n +\"[0-9]+ of 1000 solves failed [^\n]*\",\n +\"the state diverged: [^\n]*\"\n +\\]"
  RUN ${CLI} run tests/data/diverging_qn_q.yaml --json ${OUT}/cli_failed.json)
mpc_cli_test(cli.run_json_to_stdout
  MATCH "\\{\n  \"steps\": 1000,\n  \"rmse\": \\{\n    \"x\": "
  MATCH "\"failures\": \\[\\]"
  FORBID "metrics: -"
  RUN ${CLI} run sessions/tumbller_sine.yaml --quiet --json -)
mpc_cli_test(cli.run_two_outputs_to_stdout
  EXIT 2
  MATCH "error: --csv/--json/--plans: only one of them can be '-' \\(stdout\\)"
  RUN ${CLI} run sessions/tumbller_sine.yaml --json - --csv -)
mpc_cli_test(cli.parse_error_exits_2
  EXIT 2
  MATCH "session is required"
  RUN ${CLI} run)
# Ctrl+C (SIGINT) during a long run: the run stops, the trace of the steps done is written and
# the exit code is 130.
add_test(NAME cli.run_interrupted_keeps_steps_done
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_interrupt.sh ${CLI} tests/data/long_run.yaml ${OUT}/cli_interrupted
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
# The store under faults from the command line. A store held by another process past
# --store-wait: exit 4, the run kept beside the store (the metrics; the trace is in --csv) and not
# stored. Four runs writing one new store at once: all four revisions land, each with its run. A
# directory or another kind of file at --store is refused (exit 2) before the simulation. (A ';'
# would split a CMake argument: '.' stands for it in these regexes.)
add_executable(mpcstudio_hold_store_lock tools/hold_store_lock.cpp)
target_link_libraries(mpcstudio_hold_store_lock PRIVATE SQLite::SQLite3)
mpcstudio_warnings(mpcstudio_hold_store_lock)
mpc_cli_test(cli.store_busy_keeps_the_run
  MATCH "error: store [^\n]*cli_store_busy.db: busy: another process holds a lock on the store \\(waited 0.5 s\\). try again when it is done. the run was not stored but kept: metrics in [^\n]*cli_store_busy.db.unsaved-[0-9]+T[0-9]+Z-[0-9]+.json, trace in [^\n]*cli_store_busy_trace.csv\n"
  MATCH "exit code 4\n"
  MATCH "\n[^\n]*cli_store_busy.db.unsaved-[0-9]+T[0-9]+Z-[0-9]+.json\n"
  MATCH "revision 1  parent -  [^\n]*  runs 1\n"
  FORBID "revision 2"
  FORBID "unsaved-[^\n ]*[.]csv"
  RUN sh tests/cli_store.sh busy ${CLI} $<TARGET_FILE:mpcstudio_hold_store_lock> ${OUT})
mpc_cli_test(cli.store_concurrent_runs
  MATCH "revision 1  parent -  [^\n]*  runs 1\n"
  MATCH "revision 4  parent 3  [^\n]*  runs 1\n"
  FORBID "revision 5"
  FORBID "error"
  FORBID "exit code [^0]"
  RUN sh tests/cli_store.sh concurrent ${CLI} ${OUT})
mpc_cli_test(cli.store_directory_is_refused
  EXIT 2
  MATCH "^error: store sessions: is a directory, not a store file. pass a file name with --store \\(for example sessions/studio.db\\)\n$"
  RUN ${CLI} run tests/data/linear_double_integrator.yaml --store sessions)
mpc_cli_test(cli.store_foreign_file_is_refused
  EXIT 2
  MATCH "^error: store docs/screenshot.png: is not an MPC Studio store: it is a PNG image, not a SQLite database. it was left untouched. pass a new file name with --store\n$"
  RUN ${CLI} run tests/data/linear_double_integrator.yaml --store docs/screenshot.png)
# A file that cannot be written leaves nothing behind (every output goes through a temporary
# file renamed over the target): the message names the file and the reason.
mpc_cli_test(cli.run_plot_into_missing_folder
  EXIT 2
  MATCH "error: [^\n]*no_such_folder/run.png: cannot write \\(creating a temporary file in the same folder\\): No such file or directory\n"
  RUN ${CLI} run tests/data/linear_double_integrator.yaml --quiet --plot ${OUT}/no_such_folder/run.png)
mpc_cli_test(cli.render_into_missing_folder
  EXIT 2
  MATCH "error: [^\n]*no_such_folder/studio.png: cannot write \\(creating a temporary file in the same folder\\): No such file or directory\n"
  RUN ${CLI} render tests/data/linear_double_integrator.yaml --width 320 --height 240 -o ${OUT}/no_such_folder/studio.png)
