cmake_minimum_required(VERSION 3.25)
project(hrcplan VERSION 0.1.0 DESCRIPTION "Formally checked task scheduling for human-robot collaboration"
        LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(HRCPLAN_BUILD_TESTS "Build the tests" ${PROJECT_IS_TOP_LEVEL})
option(HRCPLAN_BUILD_BENCHMARKS "Build the benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(HRCPLAN_BUILD_TOOLS "Build the hrcplan command line" ON)
option(HRCPLAN_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HRCPLAN_WERROR "Treat compiler warnings as errors" OFF)
option(HRCPLAN_FUZZ "Build the libFuzzer targets in tests/fuzz (clang; tools/fuzz.sh)" OFF)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Boost 1.74 REQUIRED)

set(HRCPLAN_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(HRCPLAN_WERROR)
  list(APPEND HRCPLAN_WARNINGS -Werror)
endif()
if(HRCPLAN_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(HRCPLAN_FUZZ)
  # coverage instrumentation for libFuzzer in every library, not only the targets
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# ---------------------------------------------------------------- hrcplan::core
# The job value, parser, printer and (later) the scheduler core: Boost headers only,
# no solver, no I/O. A production cell links just this.
add_library(hrcplan_core
  lib/core/diagnostics.cpp
  lib/core/job.cpp
  lib/core/build.cpp
  lib/core/print.cpp
  lib/core/scenario.cpp
  lib/core/graph.cpp
  lib/core/state.cpp
  lib/core/needed.cpp
  lib/core/recovery.cpp
  lib/core/scheduler.cpp
  lib/core/observe.cpp
  lib/core/explain.cpp
  lib/core/simulate.cpp
  lib/core/run.cpp
  lib/core/codec.cpp
  lib/parse/grammar.cpp
  lib/parse/builder.cpp)
add_library(hrcplan::core ALIAS hrcplan_core)
set_target_properties(hrcplan_core PROPERTIES EXPORT_NAME core OUTPUT_NAME hrcplan_core)
# the one version, from project(): hrcplan/version.hpp and hrcplan --version
configure_file(cmake/version.hpp.in ${PROJECT_BINARY_DIR}/include/hrcplan/version.hpp @ONLY)
target_include_directories(hrcplan_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Boost's headers by directory, not by target: a user of the installed core needs no Boost
target_include_directories(hrcplan_core SYSTEM PRIVATE ${Boost_INCLUDE_DIRS})
target_compile_features(hrcplan_core PUBLIC cxx_std_20)
target_compile_options(hrcplan_core PRIVATE ${HRCPLAN_WARNINGS})

# ------------------------------------------------------------- hrcplan::runtime
# The cell driver on top of the core: the journal (fsync before acting, resume),
# duplicate ids, typed outputs, observers, and the JSON codec of the line
# protocol. nlohmann_json is used inside it (the journal is JSON lines) but is no
# dependency of its users: linked for the build only (header-only), so that the
# installed hrcplan::runtime asks for nothing but the core. Only the opt-in codec
# header <hrcplan/runtime/json.hpp> needs nlohmann_json (hrcplan::runtime_json).
find_package(nlohmann_json 3 CONFIG REQUIRED)
add_library(hrcplan_runtime
  lib/runtime/cell.cpp
  lib/runtime/journal.cpp
  lib/runtime/json.cpp
  lib/runtime/digest.cpp)
add_library(hrcplan::runtime ALIAS hrcplan_runtime)
set_target_properties(hrcplan_runtime PROPERTIES EXPORT_NAME runtime OUTPUT_NAME hrcplan_runtime)
target_include_directories(hrcplan_runtime PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(hrcplan_runtime PUBLIC hrcplan_core PRIVATE $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
target_compile_options(hrcplan_runtime PRIVATE ${HRCPLAN_WARNINGS})

# -------------------------------------------------------------- hrcplan::verify
# Everything that proves: static checks (Boost.Graph), the Z3 encoding; SPIN later.
# Z3 through its pkg-config file (Debian ships no CMake package for it): an
# imported target, which the installed package finds again the same way
find_package(PkgConfig REQUIRED)
pkg_check_modules(Z3 REQUIRED IMPORTED_TARGET z3)
add_library(hrcplan_verify
  verify/checks.cpp
  verify/feasibility.cpp
  verify/plan_sat.cpp
  verify/z3_schedule.cpp
  verify/relevance.cpp
  verify/replay.cpp
  verify/explore.cpp
  verify/distributed.cpp
  verify/search.cpp
  verify/failure_sets.cpp
  verify/promela.cpp
  verify/pictures.cpp
  verify/spin.cpp
  verify/verify_job.cpp)
add_library(hrcplan::verify ALIAS hrcplan_verify)
set_target_properties(hrcplan_verify PROPERTIES EXPORT_NAME verify OUTPUT_NAME hrcplan_verify)
target_include_directories(hrcplan_verify PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(hrcplan_verify PUBLIC hrcplan_core PRIVATE PkgConfig::Z3)
target_include_directories(hrcplan_verify SYSTEM PRIVATE ${Boost_INCLUDE_DIRS})
target_compile_options(hrcplan_verify PRIVATE ${HRCPLAN_WARNINGS})
# the Promela scheduler is a .pml of its own, embedded as a string at build time
file(READ ${PROJECT_SOURCE_DIR}/verify/scheduler.pml HRCPLAN_SCHEDULER_PML)
configure_file(verify/promela_scheduler.hpp.in ${PROJECT_BINARY_DIR}/generated/promela_scheduler.hpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/verify/scheduler.pml)
target_include_directories(hrcplan_verify PRIVATE ${PROJECT_BINARY_DIR}/generated)

# ---------------------------------------------------------------- command line
if(HRCPLAN_BUILD_TOOLS)
  find_package(CLI11 CONFIG REQUIRED)
  add_library(hrcplan_cli STATIC tools/cli/commands.cpp tools/cli/check.cpp tools/cli/fmt.cpp
    tools/cli/scenario_options.cpp tools/cli/simulate.cpp tools/cli/schedule.cpp tools/cli/replay.cpp
    tools/cli/verify.cpp tools/cli/export.cpp tools/cli/run.cpp tools/cli/mqtt.cpp tools/cli/pictures.cpp
    tools/cli/verify_report.cpp tools/cli/verify_text.cpp tools/cli/findings.cpp tools/cli/output_file.cpp)
  pkg_check_modules(MOSQUITTO REQUIRED IMPORTED_TARGET libmosquitto)
  find_package(Threads REQUIRED)
  target_include_directories(hrcplan_cli PUBLIC ${PROJECT_SOURCE_DIR}/tools)
  target_link_libraries(hrcplan_cli PUBLIC hrcplan_verify hrcplan_runtime CLI11::CLI11 nlohmann_json::nlohmann_json
    PkgConfig::MOSQUITTO Threads::Threads)
  target_compile_options(hrcplan_cli PRIVATE ${HRCPLAN_WARNINGS})
  # Open MPI for `verify --mpi` (one search over many processes), when it is there
  option(HRCPLAN_MPI "verify --mpi with Open MPI, when it is found" ON)
  if(HRCPLAN_MPI)
    set(MPI_CXX_SKIP_MPICXX ON) # the C API only; no deprecated C++ bindings
    find_package(MPI COMPONENTS CXX QUIET)
  endif()
  if(HRCPLAN_MPI AND MPI_CXX_FOUND)
    add_library(hrcplan_verify_mpi STATIC verify/mpi_exchange.cpp)
    target_link_libraries(hrcplan_verify_mpi PUBLIC hrcplan_verify MPI::MPI_CXX)
    target_include_directories(hrcplan_verify_mpi PUBLIC ${PROJECT_SOURCE_DIR}/verify)
    target_compile_options(hrcplan_verify_mpi PRIVATE ${HRCPLAN_WARNINGS})
    target_link_libraries(hrcplan_cli PUBLIC hrcplan_verify_mpi)
    target_compile_definitions(hrcplan_cli PUBLIC HRCPLAN_HAVE_MPI=1)
    message(STATUS "hrcplan: verify --mpi with ${MPI_CXX_LIBRARY_VERSION_STRING}")
  else()
    message(STATUS "hrcplan: built without MPI (verify --mpi says so)")
  endif()
  add_executable(hrcplan tools/hrcplan/main.cpp)
  target_link_libraries(hrcplan PRIVATE hrcplan_cli)
  install(TARGETS hrcplan RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

# -------------------------------------------------------------------- install
# one export set per component, so that find_package(hrcplan COMPONENTS core)
# asks for nothing else (COMPONENTS verify: Z3 through pkg-config; COMPONENTS
# runtime: the core only)
install(TARGETS hrcplan_core EXPORT hrcplanCoreTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS hrcplan_verify EXPORT hrcplanVerifyTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS hrcplan_runtime EXPORT hrcplanRuntimeTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/hrcplan DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${PROJECT_BINARY_DIR}/include/hrcplan/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/hrcplan)
install(EXPORT hrcplanCoreTargets NAMESPACE hrcplan:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hrcplan)
install(EXPORT hrcplanVerifyTargets NAMESPACE hrcplan:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hrcplan)
install(EXPORT hrcplanRuntimeTargets NAMESPACE hrcplan:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hrcplan)
# pkg-config, one file a library; relocatable (the prefix found from the file's
# own directory), so that `cmake --install --prefix P` works
file(RELATIVE_PATH HRCPLAN_PC_TO_PREFIX ${CMAKE_INSTALL_FULL_LIBDIR}/pkgconfig ${CMAKE_INSTALL_PREFIX})
string(REGEX REPLACE "/$" "" HRCPLAN_PC_TO_PREFIX "${HRCPLAN_PC_TO_PREFIX}")
foreach(pc core verify runtime)
  configure_file(cmake/hrcplan-${pc}.pc.in ${PROJECT_BINARY_DIR}/hrcplan-${pc}.pc @ONLY)
  install(FILES ${PROJECT_BINARY_DIR}/hrcplan-${pc}.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
endforeach()
install(FILES LICENSE DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/hrcplan)
configure_package_config_file(cmake/hrcplanConfig.cmake.in ${PROJECT_BINARY_DIR}/hrcplanConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hrcplan)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/hrcplanConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/hrcplanConfig.cmake ${PROJECT_BINARY_DIR}/hrcplanConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hrcplan)

# ------------------------------------------------------------ API reference
# `cmake --build build --target docs`: Doxygen over the public headers (the
# detail:: headers left out), into build/docs/html
find_package(Doxygen QUIET)
if(DOXYGEN_FOUND)
  set(DOXYGEN_PROJECT_NAME hrcplan)
  set(DOXYGEN_PROJECT_BRIEF "formally checked task scheduling for human-robot collaboration")
  set(DOXYGEN_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/docs)
  set(DOXYGEN_GENERATE_LATEX NO)
  set(DOXYGEN_EXTRACT_ALL YES)
  set(DOXYGEN_RECURSIVE YES)
  set(DOXYGEN_EXCLUDE_PATTERNS "*/detail/*")
  set(DOXYGEN_EXCLUDE_SYMBOLS "detail" "hrcplan::detail" "internal" "hrcplan::internal")
  set(DOXYGEN_USE_MDFILE_AS_MAINPAGE ${PROJECT_SOURCE_DIR}/docs/api.md)
  set(DOXYGEN_QUIET YES)
  set(DOXYGEN_WARN_IF_UNDOCUMENTED NO)
  doxygen_add_docs(docs ${PROJECT_SOURCE_DIR}/include/hrcplan ${PROJECT_SOURCE_DIR}/docs/api.md
    ${PROJECT_BINARY_DIR}/include/hrcplan/version.hpp
    COMMENT "the API reference (Doxygen) in ${PROJECT_BINARY_DIR}/docs/html")
endif()

if(HRCPLAN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(HRCPLAN_BUILD_BENCHMARKS)
  add_subdirectory(tests/bench)
endif()
if(HRCPLAN_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
