# An example of embedding hrcplan in a cell controller: built against the
# installed package, as a user's project would be.
cmake_minimum_required(VERSION 3.25)
project(hrcplan_cell_loop LANGUAGES CXX)
# the cell links the runtime alone (the core comes with it): it asks for nothing
# else (no solver, no Boost, no JSON library)
find_package(hrcplan 0.1 CONFIG REQUIRED COMPONENTS runtime)
if(TARGET hrcplan::verify)
  message(FATAL_ERROR "find_package(hrcplan COMPONENTS runtime) loaded hrcplan::verify too")
endif()
add_executable(cell-loop main.cpp)
target_compile_features(cell-loop PRIVATE cxx_std_20)
target_link_libraries(cell-loop PRIVATE hrcplan::runtime)
