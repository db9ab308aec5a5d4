# Every C++ source and header of the project is formatted as .clang-format says
# (tools/format.sh applies it). Run in script mode, so that the list of files is
# globbed when the test runs: a new file is checked without reconfiguring.
#   cmake -DSOURCE_DIR=... -DCLANG_FORMAT=... -P format_check.cmake
set(dirs include lib verify tools tests)
set(files)
foreach(dir ${dirs})
  file(GLOB_RECURSE found RELATIVE ${SOURCE_DIR}
       ${SOURCE_DIR}/${dir}/*.cpp ${SOURCE_DIR}/${dir}/*.hpp ${SOURCE_DIR}/${dir}/*.hpp.in)
  list(APPEND files ${found})
endforeach()
list(FILTER files EXCLUDE REGEX "(^|/)corpus/")
list(LENGTH files count)
if(count LESS 50)
  message(FATAL_ERROR "only ${count} sources found under ${SOURCE_DIR}: the check would check nothing")
endif()
execute_process(COMMAND ${CLANG_FORMAT} --style=file --dry-run --Werror ${files}
                WORKING_DIRECTORY ${SOURCE_DIR} RESULT_VARIABLE rc ERROR_VARIABLE why)
if(rc)
  string(REGEX MATCHALL "[^\n]+: error: code should be clang-formatted" bad "${why}")
  list(LENGTH bad nbad)
  string(SUBSTRING "${why}" 0 4000 shown)
  message(FATAL_ERROR "${nbad} of ${count} files are not formatted (tools/format.sh formats them):\n${shown}")
endif()
message(STATUS "${count} files, all formatted")
