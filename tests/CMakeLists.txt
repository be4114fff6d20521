include(GoogleTest)

# One GoogleTest executable per area; a test file dropped into a folder is
# picked up at the next configure.
function(hmcl_add_test_suite name folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  if(NOT sources)
    # A renamed or emptied folder must not drop its suite silently.
    message(FATAL_ERROR "test suite ${name}: no .cpp in ${CMAKE_CURRENT_SOURCE_DIR}/${folder}")
  endif()
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE GTest::gtest_main ${ARGN})
  target_compile_definitions(${name} PRIVATE
    HMCL_SOURCE_DIR="${PROJECT_SOURCE_DIR}" HMCL_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${folder})
endfunction()

hmcl_add_test_suite(hmcl_core_tests core hmcl::core)
hmcl_add_test_suite(hmcl_telemetry_tests telemetry hmcl::core)
hmcl_add_test_suite(hmcl_sim_tests sim hmcl::core hmcl::sim)
if(TARGET hmcl::firmware_host)
  hmcl_add_test_suite(hmcl_firmware_tests firmware hmcl::core hmcl::firmware_host hmcl::sim)
endif()

# Firmware in the loop under QEMU (needs the qemu preset's images).
add_subdirectory(qemu)

if(HMCL_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

# defaults.json's keys and the tables of docs/formats.md and docs/safety.md a
# client needs are generated from the code's tables: they must match them.
if(TARGET hmcl-export-config)
  add_test(NAME config_schema_generated_docs_match_the_code_tables
           COMMAND python3 ${PROJECT_SOURCE_DIR}/tools/config_schema.py
                   $<TARGET_FILE:hmcl-export-config> --check)
  set_tests_properties(config_schema_generated_docs_match_the_code_tables PROPERTIES LABELS docs)
endif()

# The layout of docs/architecture.md §1: includes run down the floors and
# sim_host's rooms, and no source or header passes 400 lines.
add_test(NAME layout_follows_the_floors_and_rooms
         COMMAND python3 ${PROJECT_SOURCE_DIR}/tools/check_layout.py --root ${PROJECT_SOURCE_DIR})
set_tests_properties(layout_follows_the_floors_and_rooms PROPERTIES LABELS docs)

# Layering: a board's tables compile with the HAL's registers and the bench's
# numbering only, no Eigen and no control code (docs/architecture.md §1).
add_library(hmcl_layering_board_without_control_code OBJECT layering/board_without_control_code.cpp)
target_include_directories(hmcl_layering_board_without_control_code PRIVATE
  ${PROJECT_SOURCE_DIR}/boards/stm32f746g-disco/include)
target_link_libraries(hmcl_layering_board_without_control_code PRIVATE hmcl::hal_stm32f7 hmcl::warnings)
