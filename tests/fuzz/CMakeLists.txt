# libFuzzer targets (docs/formats.md, "Fuzzing"): the frame decoder, the
# configuration blob decoder and validator, the scenario reader and the
# replay. A project of its own, built with clang only
# (-fsanitize=fuzzer,address,undefined), so the normal build never needs
# clang: tools/run-fuzzers.sh configures it as
#   cmake -S tests/fuzz -B build/fuzz -DCMAKE_CXX_COMPILER=clang++
cmake_minimum_required(VERSION 3.25)
project(hmcl_fuzz CXX)

if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "tests/fuzz needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

get_filename_component(root ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(nlohmann_json REQUIRED)

# Every undefined-behaviour report stops the run (no recovery), so a CI run
# fails on it; the core's own flags as in every build (cmake/HmclCompileOptions.cmake).
set(sanitizers -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
add_library(hmcl_fuzz_flags INTERFACE)
target_compile_options(hmcl_fuzz_flags INTERFACE ${sanitizers} -fno-omit-frame-pointer -ffp-contract=off
                       -fno-fast-math -Wall -Wextra -Werror)
target_link_options(hmcl_fuzz_flags INTERFACE ${sanitizers})
target_compile_definitions(hmcl_fuzz_flags INTERFACE EIGEN_NO_MALLOC EIGEN_DONT_VECTORIZE EIGEN_NO_IO EIGEN_MPL2_ONLY
                           HMCL_SCENARIO_DIR="${root}/sim_host/scenarios" HMCL_VERSION_MAJOR=0 HMCL_VERSION_MINOR=1
                           HMCL_VERSION_PATCH=0)
target_include_directories(hmcl_fuzz_flags INTERFACE ${root}/core/include ${root}/sim_host/include ${root}/sim_host/src)
target_link_libraries(hmcl_fuzz_flags INTERFACE Eigen3::Eigen nlohmann_json::nlohmann_json)

add_executable(fuzz_frames fuzz_frames.cpp)
add_executable(fuzz_config_blob fuzz_config_blob.cpp)
add_executable(fuzz_scenario fuzz_scenario.cpp ${root}/sim_host/src/scenario/scenario.cpp
               ${root}/sim_host/src/scenario/scenario_document.cpp
               ${root}/sim_host/src/scenario/scenario_events.cpp ${root}/sim_host/src/scenario/scenario_json.cpp
               ${root}/sim_host/src/scenario/hemodynamic_targets.cpp)
add_executable(fuzz_replay fuzz_replay.cpp ${root}/sim_host/src/replay/replay.cpp)
foreach(target fuzz_frames fuzz_config_blob fuzz_scenario fuzz_replay)
  target_link_libraries(${target} PRIVATE hmcl_fuzz_flags)
endforeach()
