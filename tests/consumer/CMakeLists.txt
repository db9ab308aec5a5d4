# A program outside hrcplan's tree that uses it as a user would: find_package.
cmake_minimum_required(VERSION 3.25)
project(hrcplan_consumer LANGUAGES CXX)
find_package(hrcplan 0.1 CONFIG REQUIRED COMPONENTS core verify runtime)
# the runtime's JSON codec: hrcplan::runtime with nlohmann_json, when it is found
if(NOT TARGET hrcplan::runtime_json)
  message(FATAL_ERROR "no hrcplan::runtime_json: nlohmann_json was not found beside hrcplan::runtime")
endif()
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE hrcplan::core hrcplan::verify hrcplan::runtime_json)
