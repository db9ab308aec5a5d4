find_package(GTest REQUIRED)
find_package(rapidcheck CONFIG REQUIRED)
include(GoogleTest)

set(HRCPLAN_TEST_DEFS HRCPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}" HRCPLAN_BINARY="$<TARGET_FILE:hrcplan>")

function(hrcplan_test name label)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
  target_link_libraries(${name} PRIVATE hrcplan_cli hrcplan::verify GTest::gtest GTest::gtest_main rapidcheck)
  target_compile_definitions(${name} PRIVATE ${HRCPLAN_TEST_DEFS})
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} ${HRCPLAN_TEST_PROPERTIES} DISCOVERY_TIMEOUT 60)
endfunction()

hrcplan_test(unit_tests unit
  unit/parse_test.cpp
  unit/hostile_test.cpp
  unit/job_test.cpp
  unit/print_test.cpp
  unit/checks_test.cpp
  unit/golden_test.cpp
  unit/cli_test.cpp
  unit/scheduler_test.cpp
  unit/golden_runs_test.cpp
  unit/replay_test.cpp
  unit/verify_test.cpp
  unit/verify_job_test.cpp
  unit/run_test.cpp
  unit/edges_test.cpp
  unit/journal_test.cpp
  unit/fuzz_corpus_test.cpp
  unit/mqtt_test.cpp
  unit/pictures_test.cpp
  unit/verdicts_test.cpp
  unit/abandon_test.cpp
  unit/package_test.cpp
  unit/search_test.cpp
  unit/conventions_test.cpp
  unit/runtime_test.cpp
  unit/shapes_test.cpp
  unit/por_bound_test.cpp
  unit/fresh_shapes_test.cpp
  unit/verifier_faults_test.cpp
  unit/faults_test.cpp)

# verify --html and the pictures in headless Chromium (label browser: not rerun
# under the sanitizers, which would check Chromium's time rather than ours)
find_package(PNG REQUIRED)
add_executable(browser_tests browser/report_browser_test.cpp)
target_link_libraries(browser_tests PRIVATE GTest::gtest GTest::gtest_main PNG::PNG hrcplan::core)
target_compile_definitions(browser_tests PRIVATE ${HRCPLAN_TEST_DEFS})
gtest_discover_tests(browser_tests PROPERTIES LABELS browser TIMEOUT 300 DISCOVERY_TIMEOUT 60)

hrcplan_test(shapes_spin_tests model unit/shapes_spin_test.cpp)

hrcplan_test(property_tests property
  property/job_properties.cpp
  property/scheduler_properties.cpp
  property/z3_properties.cpp
  property/replay_properties.cpp
  property/step_properties.cpp
  property/codec_properties.cpp
  property/failure_sets_properties.cpp
  property/reductions_properties.cpp)

# The hrcplan binary itself, as a user runs it: exit codes.
add_test(NAME cli.check_models COMMAND hrcplan check
  ${PROJECT_SOURCE_DIR}/models/figure-1.job ${PROJECT_SOURCE_DIR}/models/casing-assembly.job
  ${PROJECT_SOURCE_DIR}/models/casing-assembly-parallel.job ${PROJECT_SOURCE_DIR}/models/gearbox-assembly.job)
add_test(NAME cli.check_broken_fails COMMAND hrcplan check ${PROJECT_SOURCE_DIR}/models/broken/cycle.job)
set_tests_properties(cli.check_broken_fails PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.fmt_models_canonical COMMAND hrcplan fmt --check ${PROJECT_SOURCE_DIR}/models/casing-assembly.job)
set_tests_properties(cli.check_models cli.check_broken_fails cli.fmt_models_canonical PROPERTIES LABELS cli)

# A consumer project outside the tree, built against the installed package.
add_test(NAME install.consumer
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBINARY_DIR=${PROJECT_BINARY_DIR}
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer-work -DCXX=${CMAKE_CXX_COMPILER}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake)
set_tests_properties(install.consumer PROPERTIES LABELS install TIMEOUT 600)

# The README's first command's job, as a user runs it: verify the casing model.
add_test(NAME cli.verify_casing COMMAND hrcplan verify ${PROJECT_SOURCE_DIR}/models/casing-assembly.job)
add_test(NAME cli.verify_seeded_bug_fails COMMAND hrcplan verify ${PROJECT_SOURCE_DIR}/models/broken-runtime/failure-then-loss.job)
set_tests_properties(cli.verify_seeded_bug_fails PROPERTIES WILL_FAIL TRUE)
set_tests_properties(cli.verify_casing cli.verify_seeded_bug_fails PROPERTIES LABELS cli)

# SPIN against the explorer: slower (each case builds pan.c), so few cases, and
# not under the sanitizers (label model).
set(HRCPLAN_TEST_PROPERTIES ENVIRONMENT "RC_PARAMS=max_success=60" TIMEOUT 900)
hrcplan_test(model_tests model
  unit/spin_test.cpp
  unit/verifier_faults_spin_test.cpp
  property/engine_agreement_properties.cpp)
unset(HRCPLAN_TEST_PROPERTIES)
# --no-reduction: SPIN's state count is compared with the explorer's own
# verify --mpi: one search over 3 processes (mpirun --oversubscribe on localhost)
# gives the verdict and the state count of one process (label mpi: not rerun
# under the sanitizers, whose leak checker would judge Open MPI's own allocations)
if(TARGET hrcplan_verify_mpi AND MPIEXEC_EXECUTABLE)
  foreach(case "casing;models/casing-assembly.job;OFF;--no-reduction"
                "gearbox;models/gearbox-assembly.job;OFF;--max-failures 1"
                "seeded_bug;models/broken-runtime/failure-then-loss.job;ON;--max-failures 2")
    list(GET case 0 name)
    list(GET case 1 job)
    list(GET case 2 fails)
    list(GET case 3 extra)
    add_test(NAME mpi.verify_${name}_np3 COMMAND ${CMAKE_COMMAND} -DMPIEXEC=${MPIEXEC_EXECUTABLE}
      -DHRCPLAN=$<TARGET_FILE:hrcplan> -DJOB=${PROJECT_SOURCE_DIR}/${job} -DFAILS=${fails} "-DEXTRA=${extra}"
      -P ${CMAKE_CURRENT_SOURCE_DIR}/mpi/compare.cmake)
    set_tests_properties(mpi.verify_${name}_np3 PROPERTIES LABELS mpi TIMEOUT 600)
  endforeach()
endif()

# every source is formatted as .clang-format says (tools/format.sh formats them)
# (required: a test suite that skipped it would pass without checking)
find_program(HRCPLAN_CLANG_FORMAT NAMES clang-format clang-format-14 REQUIRED)
add_test(NAME format.check COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
  -DCLANG_FORMAT=${HRCPLAN_CLANG_FORMAT} -P ${CMAKE_CURRENT_SOURCE_DIR}/format_check.cmake)
set_tests_properties(format.check PROPERTIES LABELS format TIMEOUT 300)

# the API reference builds, and has the pages of the public types
if(TARGET docs)
  add_test(NAME docs.api_reference COMMAND ${CMAKE_COMMAND} -DBUILD=${PROJECT_BINARY_DIR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/docs_check.cmake)
  set_tests_properties(docs.api_reference PROPERTIES LABELS docs TIMEOUT 300)
endif()

add_test(NAME model.verify_gearbox COMMAND hrcplan verify --no-reduction ${PROJECT_SOURCE_DIR}/models/gearbox-assembly.job)
set_tests_properties(model.verify_gearbox PROPERTIES LABELS model TIMEOUT 900)
