# Installs the build tree into a fresh prefix, then configures, builds and runs
# tests/consumer against it with find_package(hrcplan).
file(REMOVE_RECURSE ${WORK_DIR})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BINARY_DIR} --prefix ${WORK_DIR}/prefix
                RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "install failed: ${rc}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/consumer -B ${WORK_DIR}/build
                        -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "configuring the consumer failed: ${rc}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK_DIR}/build RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "building the consumer failed: ${rc}")
endif()
execute_process(COMMAND ${WORK_DIR}/build/consumer RESULT_VARIABLE rc OUTPUT_VARIABLE out)
message("${out}")
if(rc)
  message(FATAL_ERROR "the consumer failed: ${rc}")
endif()
string(FIND "${out}" "{\"actor\":\"R\",\"description\":\"Place\",\"event\":\"start\",\"task\":\"A\"}" start_line)
if(NOT out MATCHES "errors: 0" OR NOT out MATCHES "hrcplan [0-9]+\\.[0-9]+\\.[0-9]+"
   OR NOT out MATCHES "verify: holds, [0-9]+ scenarios" OR NOT out MATCHES "fragile: violated"
   OR start_line EQUAL -1)
  message(FATAL_ERROR "unexpected consumer output")
endif()

# pkg-config, one file a library, from the installed prefix
find_program(PKG_CONFIG pkg-config REQUIRED)
foreach(pc core verify runtime)
  execute_process(COMMAND ${CMAKE_COMMAND} -E env PKG_CONFIG_PATH=${WORK_DIR}/prefix/lib/pkgconfig:${WORK_DIR}/prefix/lib/x86_64-linux-gnu/pkgconfig
                          ${PKG_CONFIG} --cflags --libs hrcplan-${pc}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE flags ERROR_VARIABLE why)
  string(REGEX MATCH "-I([^ ]+)" include_flag "${flags}")
  if(rc OR NOT flags MATCHES "-lhrcplan_core" OR NOT flags MATCHES "-lhrcplan_${pc}"
     OR NOT EXISTS "${CMAKE_MATCH_1}/hrcplan/version.hpp")
    message(FATAL_ERROR "pkg-config hrcplan-${pc}: ${rc} ${flags} ${why}")
  endif()
endforeach()
# a program built by hand from pkg-config alone links: the libraries are static,
# so what they use (Z3 for verify) is in the public Requires
execute_process(COMMAND ${CMAKE_COMMAND} -E env PKG_CONFIG_PATH=${WORK_DIR}/prefix/lib/pkgconfig:${WORK_DIR}/prefix/lib/x86_64-linux-gnu/pkgconfig
                        ${PKG_CONFIG} --cflags --libs hrcplan-verify
                RESULT_VARIABLE rc OUTPUT_VARIABLE flags OUTPUT_STRIP_TRAILING_WHITESPACE)
separate_arguments(flags UNIX_COMMAND "${flags}")
execute_process(COMMAND ${CXX} ${SOURCE_DIR}/tests/consumer/pkgconfig_verify.cpp ${flags}
                        -o ${WORK_DIR}/pkgconfig_verify
                RESULT_VARIABLE rc ERROR_VARIABLE why)
if(rc)
  message(FATAL_ERROR "a program built from pkg-config hrcplan-verify does not link: ${why}")
endif()
execute_process(COMMAND ${WORK_DIR}/pkgconfig_verify RESULT_VARIABLE rc OUTPUT_VARIABLE out)
if(rc OR NOT out MATCHES "errors 0")
  message(FATAL_ERROR "the pkg-config program failed: ${rc} ${out}")
endif()
if(NOT EXISTS ${WORK_DIR}/prefix/share/doc/hrcplan/LICENSE)
  message(FATAL_ERROR "the licence is not installed")
endif()

# The embedding example under tools/examples: built against the same prefix (it
# links hrcplan::runtime only) and run on the casing model (it must finish, after
# a recovery, with no rejection).
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR}/tools/examples/cell-loop -B ${WORK_DIR}/example
                        -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "configuring the example failed: ${rc}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK_DIR}/example RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "building the example failed: ${rc}")
endif()
execute_process(COMMAND ${WORK_DIR}/example/cell-loop ${SOURCE_DIR}/models/casing-assembly.job
                RESULT_VARIABLE rc OUTPUT_VARIABLE out)
message("${out}")
if(rc OR NOT out MATCHES "failed\\(T4, restorable\\)" OR NOT out MATCHES "finished at" OR NOT out MATCHES "duplicate report rejected: yes")
  message(FATAL_ERROR "the embedding example did not run as expected: ${rc}")
endif()

# ... and on a job where a running task is abandoned: the cell stops it and drops
# its stale report (nothing is rejected)
execute_process(COMMAND ${WORK_DIR}/example/cell-loop ${SOURCE_DIR}/models/regressions/abandon.job
                RESULT_VARIABLE rc OUTPUT_VARIABLE out)
message("${out}")
if(rc OR NOT out MATCHES "stop A on R \\(abandoned\\)" OR NOT out MATCHES "finished at")
  message(FATAL_ERROR "the embedding example did not handle the abandoned task: ${rc}")
endif()

# ... and crash-safe through the runtime's journal: a run that ends abruptly after
# 5 events (std::_Exit, as a crash: no destructor runs), then the same job resumed
# from its journal, goes on where it stopped (no task started twice, the monitor's
# redelivered last report a duplicate) and finishes after as many events as the
# run in one go
execute_process(COMMAND ${WORK_DIR}/example/cell-loop ${SOURCE_DIR}/models/casing-assembly.job
                RESULT_VARIABLE rc OUTPUT_VARIABLE out)
if(rc OR NOT out MATCHES "finished at [0-9.]+ after ([0-9]+) events")
  message(FATAL_ERROR "the embedding example did not count its events: ${rc}\n${out}")
endif()
set(events_in_one_go ${CMAKE_MATCH_1})
set(journal ${WORK_DIR}/cell-loop.journal)
file(REMOVE ${journal})
execute_process(COMMAND ${WORK_DIR}/example/cell-loop ${SOURCE_DIR}/models/casing-assembly.job
                        --journal ${journal} --stop-after 5
                RESULT_VARIABLE rc OUTPUT_VARIABLE out)
message("${out}")
if(NOT rc EQUAL 3 OR NOT out MATCHES "stopped after 5 events" OR NOT EXISTS ${journal})
  message(FATAL_ERROR "the example did not stop after 5 events with a journal: ${rc}")
endif()
file(STRINGS ${journal} journal_lines)
list(LENGTH journal_lines n)
if(NOT n EQUAL 6 OR NOT journal_lines MATCHES "\"journal\":1")
  message(FATAL_ERROR "the journal is not a header and 5 events: ${n} lines")
endif()
# without --resume an existing journal is refused
execute_process(COMMAND ${WORK_DIR}/example/cell-loop ${SOURCE_DIR}/models/casing-assembly.job
                        --journal ${journal} RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 1 OR NOT err MATCHES "exists")
  message(FATAL_ERROR "the example overwrote an existing journal: ${rc} ${err}")
endif()
execute_process(COMMAND ${WORK_DIR}/example/cell-loop ${SOURCE_DIR}/models/casing-assembly.job
                        --journal ${journal} --resume
                RESULT_VARIABLE rc OUTPUT_VARIABLE out)
message("${out}")
if(rc OR NOT out MATCHES "resumed from 5 events" OR NOT out MATCHES "redelivered \"e5\": duplicate, not applied"
   OR out MATCHES "start T1 on" OR NOT out MATCHES "finished at [0-9.]+ after ${events_in_one_go} events")
  message(FATAL_ERROR "the resumed example did not go on from its journal: ${rc}")
endif()
