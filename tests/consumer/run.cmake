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
if(NOT out MATCHES "errors: 0")
  message(FATAL_ERROR "unexpected consumer output")
endif()

# The embedding example under tools/examples: built against the same prefix and
# run on the casing model (it must finish, after a recovery, with no rejection).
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
