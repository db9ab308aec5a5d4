# A program outside hrcplan's tree that uses it as a user would: find_package.
cmake_minimum_required(VERSION 3.25)
project(hrcplan_consumer LANGUAGES CXX)
find_package(hrcplan 0.1 CONFIG REQUIRED COMPONENTS core verify)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE hrcplan::core hrcplan::verify)
