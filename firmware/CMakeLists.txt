# firmware/: the application template (both builds) and, in the cross build,
# the image: startup, vector table, fault handlers, main.

# Application headers are included as "firmware/<name>.hpp".
add_library(hmcl_firmware_app INTERFACE)
target_include_directories(hmcl_firmware_app INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(hmcl_firmware_app INTERFACE hmcl::core hmcl::hal hmcl::hal_stm32f7)

if(NOT CMAKE_CROSSCOMPILING)
  # For host tests: the application, the HAL fakes and the board tables.
  add_library(hmcl_firmware_host INTERFACE)
  add_library(hmcl::firmware_host ALIAS hmcl_firmware_host)
  target_link_libraries(hmcl_firmware_host INTERFACE hmcl_firmware_app hmcl::hal_host hmcl::board
    hmcl::board_qemu_mps2_an500)
  return()
endif()

set(HMCL_FLASH_BUDGET_BYTES 98304 CACHE STRING "Flash budget of the firmware image (docs/performance.md, Firmware: 96 KiB)")
set(HMCL_RAM_BUDGET_BYTES 32768 CACHE STRING "Static RAM budget of the firmware image (docs/performance.md, Firmware: 32 KiB)")

get_target_property(hmcl_linker_script hmcl::board HMCL_LINKER_SCRIPT)
get_target_property(hmcl_openocd_board hmcl::board HMCL_OPENOCD_BOARD)
set(hmcl_check_image ${CMAKE_CURRENT_SOURCE_DIR}/cmake/check_image.cmake)

# Links `target` as a firmware image with the board's linker script and a map file.
function(hmcl_link_as_image target)
  target_link_options(${target} PRIVATE -T${hmcl_linker_script} -Wl,-Map=$<TARGET_FILE_DIR:${target}>/${target}.map)
  set_property(TARGET ${target} APPEND PROPERTY LINK_DEPENDS ${hmcl_linker_script})
  set_target_properties(${target} PROPERTIES SUFFIX .elf)
endfunction()

enable_testing()
if(HMCL_BOARD STREQUAL "qemu-mps2-an500")
  add_subdirectory(mps2)  # the emulated board's images and their tests
  return()
endif()

add_executable(hmcl_firmware startup.cpp vector_table.cpp fault_handlers.cpp main.cpp)
target_link_libraries(hmcl_firmware PRIVATE hmcl_firmware_app hmcl::board hmcl::warnings)
target_compile_definitions(hmcl_firmware PRIVATE
  HMCL_VERSION_MAJOR=${PROJECT_VERSION_MAJOR} HMCL_VERSION_MINOR=${PROJECT_VERSION_MINOR}
  HMCL_VERSION_PATCH=${PROJECT_VERSION_PATCH})
hmcl_link_as_image(hmcl_firmware)
add_custom_command(TARGET hmcl_firmware POST_BUILD
  COMMAND ${CMAKE_OBJCOPY} -O binary $<TARGET_FILE:hmcl_firmware> $<TARGET_FILE_DIR:hmcl_firmware>/hmcl_firmware.bin
  COMMAND ${CMAKE_OBJCOPY} -O ihex $<TARGET_FILE:hmcl_firmware> $<TARGET_FILE_DIR:hmcl_firmware>/hmcl_firmware.hex
  COMMAND ${CMAKE_COMMAND} -DELF=$<TARGET_FILE:hmcl_firmware> -DNM=${CMAKE_NM} -DSIZE=${CMAKE_SIZE}
          -DFLASH_BUDGET=${HMCL_FLASH_BUDGET_BYTES} -DRAM_BUDGET=${HMCL_RAM_BUDGET_BYTES} -P ${hmcl_check_image}
  COMMENT "hmcl_firmware: .bin, .hex, size report and image check"
  VERBATIM)

# Proof that the image check bites: an image with heap and exceptions,
# linked the same way but not checked at build time (ctest checks it).
add_executable(hmcl_forbidden_symbols_probe probe/forbidden_symbols_probe.cpp)
target_compile_options(hmcl_forbidden_symbols_probe PRIVATE -fexceptions)
hmcl_link_as_image(hmcl_forbidden_symbols_probe)

enable_testing()
add_test(NAME image_check_passes_for_firmware
  COMMAND ${CMAKE_COMMAND} -DELF=$<TARGET_FILE:hmcl_firmware> -DNM=${CMAKE_NM} -DSIZE=${CMAKE_SIZE}
          -DFLASH_BUDGET=${HMCL_FLASH_BUDGET_BYTES} -DRAM_BUDGET=${HMCL_RAM_BUDGET_BYTES} -P ${hmcl_check_image})
add_test(NAME image_check_rejects_heap_and_exceptions
  COMMAND ${CMAKE_COMMAND} -DELF=$<TARGET_FILE:hmcl_forbidden_symbols_probe> -DNM=${CMAKE_NM} -DSIZE=${CMAKE_SIZE}
          -DFLASH_BUDGET=${HMCL_FLASH_BUDGET_BYTES} -DRAM_BUDGET=${HMCL_RAM_BUDGET_BYTES} -P ${hmcl_check_image})
set_tests_properties(image_check_rejects_heap_and_exceptions PROPERTIES
  PASS_REGULAR_EXPRESSION "forbidden symbols linked:.*malloc.*_Znwj.*__cxa_throw|forbidden symbols linked:.*__cxa_throw.*malloc"
  FAIL_REGULAR_EXPRESSION "image check passed")
add_test(NAME image_check_rejects_over_budget
  COMMAND ${CMAKE_COMMAND} -DELF=$<TARGET_FILE:hmcl_firmware> -DNM=${CMAKE_NM} -DSIZE=${CMAKE_SIZE}
          -DFLASH_BUDGET=1024 -DRAM_BUDGET=1024 -P ${hmcl_check_image})
set_tests_properties(image_check_rejects_over_budget PROPERTIES
  PASS_REGULAR_EXPRESSION "flash use [0-9]+ B exceeds the budget of 1024 B.*static RAM [0-9]+ B exceeds"
  FAIL_REGULAR_EXPRESSION "image check passed")

# Flashing and debugging through the board's ST-LINK (docs/firmware.md).
find_program(HMCL_OPENOCD openocd)
find_program(HMCL_ST_FLASH st-flash)
find_program(HMCL_GDB NAMES arm-none-eabi-gdb gdb-multiarch)
if(HMCL_OPENOCD)
  add_custom_target(flash
    COMMAND ${HMCL_OPENOCD} -f ${hmcl_openocd_board} -c "program $<TARGET_FILE:hmcl_firmware> verify reset exit"
    DEPENDS hmcl_firmware USES_TERMINAL VERBATIM)
endif()
if(HMCL_ST_FLASH)
  add_custom_target(flash-stlink
    COMMAND ${HMCL_ST_FLASH} --reset write $<TARGET_FILE_DIR:hmcl_firmware>/hmcl_firmware.bin 0x08000000
    DEPENDS hmcl_firmware USES_TERMINAL VERBATIM)
endif()
if(HMCL_GDB AND HMCL_OPENOCD)
  add_custom_target(debug
    COMMAND ${HMCL_GDB} -x ${CMAKE_CURRENT_SOURCE_DIR}/debug/openocd.gdb $<TARGET_FILE:hmcl_firmware>
    DEPENDS hmcl_firmware USES_TERMINAL VERBATIM)
endif()
