# Host side: the SUNDIALS plant of the bench, sensor and actuator models, the
# scenario runner hmcl-sim and (later) the replay tool.
add_library(hmcl_sim STATIC
  src/plant/bench_plant.cpp
  src/plant/plant_equations.cpp
  src/plant/rk4_integrator.cpp
  src/plant/sundials_integrators.cpp
  src/plant/sensor_model.cpp
  src/plant/sensor_chain.cpp
  src/scenario/scenario.cpp
  src/scenario/scenario_document.cpp
  src/scenario/hemodynamic_targets.cpp
  src/scenario/scenario_events.cpp
  src/scenario/scenario_json.cpp
  src/scenario/config_export.cpp
  src/drive/open_loop_drive.cpp
  src/drive/closed_loop_drive.cpp
  src/drive/link_log.cpp
  src/drive/target_link.cpp
  src/drive/qemu_link.cpp
  src/drive/serial_port_link.cpp
  src/drive/lockstep_drive.cpp
  src/drive/in_process_target.cpp
  src/drive/target_report.cpp
  src/run/beat_waveform.cpp
  src/run/run_summary.cpp
  src/run/csv_rows.cpp
  src/run/run.cpp
  src/run/summary_printout.cpp
  src/run/plot.cpp
  src/replay/replay.cpp
  src/replay/report_printout.cpp
  src/fit/fit.cpp)
add_library(hmcl::sim ALIAS hmcl_sim)
target_include_directories(hmcl_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# The firmware's Application on the HAL fakes is the host's logged target (drive/in_process_target.cpp).
target_link_libraries(hmcl_sim PRIVATE hmcl_firmware_app hmcl::hal_host)
# hmcl-replay decodes on a second thread (replay/replay.cpp).
find_package(Threads REQUIRED)
target_link_libraries(hmcl_sim PRIVATE Threads::Threads)
target_link_libraries(hmcl_sim PUBLIC hmcl::core nlohmann_json::nlohmann_json
  SUNDIALS::cvode_static SUNDIALS::arkode_static SUNDIALS::nvecserial_static SUNDIALS::sunlinsoldense_static
  SUNDIALS::sunmatrixdense_static)
target_compile_definitions(hmcl_sim PRIVATE
  HMCL_SCENARIO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/scenarios" HMCL_TOOLS_DIR="${PROJECT_SOURCE_DIR}/tools"
  HMCL_VERSION_MAJOR=${PROJECT_VERSION_MAJOR} HMCL_VERSION_MINOR=${PROJECT_VERSION_MINOR}
  HMCL_VERSION_PATCH=${PROJECT_VERSION_PATCH})

add_executable(hmcl-sim src/apps/hmcl_sim_main.cpp src/apps/hmcl_sim_options.cpp)
target_link_libraries(hmcl-sim PRIVATE hmcl::sim)
# The lockstep firmware image that `--target qemu` runs by default: the qemu
# preset's build (a cross build, so not a target of this one).
set(HMCL_QEMU_IMAGE "${PROJECT_SOURCE_DIR}/build/qemu/firmware/mps2/hmcl_firmware_qemu.elf" CACHE FILEPATH
    "Firmware image hmcl-sim --target qemu runs unless --image or HMCL_QEMU_IMAGE names another")
target_compile_definitions(hmcl-sim PRIVATE HMCL_DEFAULT_QEMU_IMAGE="${HMCL_QEMU_IMAGE}")

# The controller configuration of a scenario as a C++ header holding its
# config blob (boards carry one as their built-in default).
add_executable(hmcl-export-config src/apps/export_config_main.cpp src/apps/client_tables.cpp)
target_link_libraries(hmcl-export-config PRIVATE hmcl::sim hmcl_firmware_app)

# Link logs (hmcl-sim --log, or recorded from a board) replayed through the core.
add_executable(hmcl-replay src/apps/hmcl_replay_main.cpp)
target_link_libraries(hmcl-replay PRIVATE hmcl::sim)
