# Host side: the SUNDIALS plant of the bench, sensor and actuator models, the
# scenario runner hmcl-sim and (later) the replay tool.
add_library(hmcl_sim STATIC
  src/bench_plant.cpp
  src/scenario.cpp
  src/hemodynamic_targets.cpp
  src/scenario_events.cpp
  src/scenario_json.cpp
  src/sensor_model.cpp
  src/open_loop_drive.cpp
  src/closed_loop_drive.cpp
  src/beat_waveform.cpp
  src/run_summary.cpp
  src/run.cpp
  src/link_log.cpp
  src/target_link.cpp
  src/lockstep_drive.cpp
  src/replay.cpp
  src/fit.cpp)
add_library(hmcl::sim ALIAS hmcl_sim)
target_include_directories(hmcl_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# The firmware's Application on the HAL fakes is the host's logged target (lockstep_drive.cpp).
target_link_libraries(hmcl_sim PRIVATE hmcl_firmware_app hmcl::hal_host)
# hmcl-replay decodes on a second thread (replay.cpp).
find_package(Threads REQUIRED)
target_link_libraries(hmcl_sim PRIVATE Threads::Threads)
target_link_libraries(hmcl_sim PUBLIC hmcl::core nlohmann_json::nlohmann_json
  SUNDIALS::cvode_static SUNDIALS::arkode_static SUNDIALS::nvecserial_static SUNDIALS::sunlinsoldense_static
  SUNDIALS::sunmatrixdense_static)
target_compile_definitions(hmcl_sim PRIVATE
  HMCL_SCENARIO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/scenarios"
  HMCL_VERSION_MAJOR=${PROJECT_VERSION_MAJOR} HMCL_VERSION_MINOR=${PROJECT_VERSION_MINOR}
  HMCL_VERSION_PATCH=${PROJECT_VERSION_PATCH})

add_executable(hmcl-sim src/hmcl_sim_main.cpp)
target_link_libraries(hmcl-sim PRIVATE hmcl::sim)
# The lockstep firmware image that `--target qemu` runs by default: the qemu
# preset's build (a cross build, so not a target of this one).
set(HMCL_QEMU_IMAGE "${PROJECT_SOURCE_DIR}/build/qemu/firmware/mps2/hmcl_firmware_qemu.elf" CACHE FILEPATH
    "Firmware image hmcl-sim --target qemu runs unless --image or HMCL_QEMU_IMAGE names another")
target_compile_definitions(hmcl-sim PRIVATE HMCL_TOOLS_DIR="${PROJECT_SOURCE_DIR}/tools"
  HMCL_DEFAULT_QEMU_IMAGE="${HMCL_QEMU_IMAGE}")

# The controller configuration of a scenario as a C++ header holding its
# config blob (boards carry one as their built-in default).
add_executable(hmcl-export-config src/export_config_main.cpp src/client_tables.cpp)
target_link_libraries(hmcl-export-config PRIVATE hmcl::sim hmcl_firmware_app)

# Link logs (hmcl-sim --log, or recorded from a board) replayed through the core.
add_executable(hmcl-replay src/hmcl_replay_main.cpp)
target_link_libraries(hmcl-replay PRIVATE hmcl::sim)
