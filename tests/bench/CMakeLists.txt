find_package(benchmark REQUIRED)
find_package(nlohmann_json 3 CONFIG REQUIRED)
add_executable(parse_check_bench parse_check_bench.cpp)
target_link_libraries(parse_check_bench PRIVATE hrcplan::verify benchmark::benchmark nlohmann_json::nlohmann_json)
