cmake_minimum_required(VERSION 3.25)
# C is enabled because Debian's VTK config pulls in MPI::MPI_C (STACK.md).
project(kestrel VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(KESTREL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(KESTREL_BUILD_OCU "Build the Qt operator control unit" ON)
option(KESTREL_BUILD_TESTS "Build the tests and benchmarks" ON)
# The benchmark tools time code, which the sanitizer build (packaging/test.sh) does not: it skips them.
option(KESTREL_BUILD_BENCHMARKS "Build the benchmark tools along with the tests" ON)

add_compile_options(-Wall -Wextra)
if(KESTREL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)

if(KESTREL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  find_package(benchmark REQUIRED)
endif()

# kestrel_test(NAME SOURCES a.cc b.cc LIBS x y [ENV K=V ...]) adds one GoogleTest binary as one test.
function(kestrel_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;ENV" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES TIMEOUT 300 ENVIRONMENT "KESTREL_SOURCE_DIR=${PROJECT_SOURCE_DIR};${T_ENV}")
endfunction()

add_subdirectory(shared)
add_subdirectory(agent)
if(KESTREL_BUILD_OCU)
  add_subdirectory(ocu)
endif()
if(KESTREL_BUILD_TESTS)
  add_subdirectory(tests)
endif()
