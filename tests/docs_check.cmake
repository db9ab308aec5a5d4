# builds the `docs` target and checks that Doxygen documented the public API:
# the main page, the core's State, the explorer's options and the runtime's Cell,
# with their text
execute_process(COMMAND ${CMAKE_COMMAND} --build ${BUILD} --target docs RESULT_VARIABLE rc OUTPUT_VARIABLE out
  ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the docs target failed:\n${out}\n${err}")
endif()
foreach(page index.html classhrcplan_1_1State.html structhrcplan_1_1verify_1_1ExploreOptions.html
             classhrcplan_1_1runtime_1_1Cell.html)
  if(NOT EXISTS ${BUILD}/docs/html/${page})
    message(FATAL_ERROR "no ${page} in ${BUILD}/docs/html")
  endif()
endforeach()
file(READ ${BUILD}/docs/html/structhrcplan_1_1verify_1_1ExploreOptions.html options)
if(NOT options MATCHES "Hash compaction")
  message(FATAL_ERROR "ExploreOptions' page lacks its comments")
endif()
file(READ ${BUILD}/docs/html/classhrcplan_1_1runtime_1_1Cell.html cell)
if(NOT cell MATCHES "fsynced")
  message(FATAL_ERROR "Cell's page lacks its comments")
endif()
file(GLOB detail ${BUILD}/docs/html/*detail* ${BUILD}/docs/html/*internal*)
if(detail)
  message(FATAL_ERROR "detail:: or internal:: is in the reference: ${detail}")
endif()
