# libFuzzer harnesses for the core's entry points that take outside data (docs/fuzzing.md).
# A standalone project built with clang by scripts/fuzz.sh (`make fuzz`):
#   cmake -S fuzz -B build/fuzz -DCMAKE_CXX_COMPILER=clang++-14 && cmake --build build/fuzz
# It compiles src/core/*.cpp itself, instrumented like the harnesses. Targets per harness:
#   <name>_fuzz    libFuzzer binary (-fsanitize=fuzzer,address,undefined)
#   <name>_replay  the same harness with fuzz/replay_main.cpp (ASan + UBSan, no libFuzzer):
#                  replays files, reproduces findings, writes seeds (--write-seeds)
# The main package builds the replay drivers too (gcc, no sanitizers) for `make test`.
cmake_minimum_required(VERSION 3.10)
project(racecar_mcl_fuzz CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
get_filename_component(MCL_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/.." ABSOLUTE)

find_package(Eigen3 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(yaml-cpp REQUIRED)
find_package(Threads REQUIRED)

# UBSan findings must abort so libFuzzer reports them with the input.
set(SANITIZERS address,undefined)
set(SAN_FLAGS -g -O1 -fno-omit-frame-pointer -fno-sanitize-recover=all -Wall -Wextra)

file(GLOB CORE_SOURCES "${MCL_ROOT}/src/core/*.cpp")
add_library(mcl_core_fuzz STATIC ${CORE_SOURCES})
target_include_directories(mcl_core_fuzz PUBLIC "${MCL_ROOT}/include" ${EIGEN3_INCLUDE_DIRS}
  ${OpenCV_INCLUDE_DIRS})
target_compile_options(mcl_core_fuzz PUBLIC ${SAN_FLAGS} -fsanitize=${SANITIZERS}
  PRIVATE -fsanitize=fuzzer-no-link)
target_link_libraries(mcl_core_fuzz PUBLIC ${OpenCV_LIBS} yaml-cpp Threads::Threads
  -fsanitize=${SANITIZERS})

set(HARNESSES scan grid map_file pose)
foreach(name ${HARNESSES})
  add_executable(${name}_fuzz ${name}_fuzz.cpp)
  target_compile_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(${name}_fuzz PRIVATE MCL_SOURCE_DIR="${MCL_ROOT}")
  target_link_libraries(${name}_fuzz mcl_core_fuzz -fsanitize=fuzzer)
  add_executable(${name}_replay ${name}_fuzz.cpp replay_main.cpp)
  target_compile_definitions(${name}_replay PRIVATE MCL_SOURCE_DIR="${MCL_ROOT}")
  target_link_libraries(${name}_replay mcl_core_fuzz)
endforeach()
