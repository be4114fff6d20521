# HAL interfaces (concepts, no board, no MCU): usable everywhere.
add_library(hmcl_hal INTERFACE)
add_library(hmcl::hal ALIAS hmcl_hal)
target_include_directories(hmcl_hal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hmcl_hal INTERFACE hmcl::layout)
target_compile_features(hmcl_hal INTERFACE cxx_std_20)

# STM32F7 register definitions and drivers. Header-only; the register and
# pin definitions are plain data and also compile on the host (board tables
# and host tests include them), the drivers only ever run on the MCU.
add_library(hmcl_hal_stm32f7 INTERFACE)
add_library(hmcl::hal_stm32f7 ALIAS hmcl_hal_stm32f7)
target_include_directories(hmcl_hal_stm32f7 INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/stm32f7/include)
target_link_libraries(hmcl_hal_stm32f7 INTERFACE hmcl::hal)

# MPS2 (AN500, Cortex-M7 under QEMU) drivers: CMSDK UART, SysTick as an
# instruction counter, semihosting exit. The Cortex-M7 core peripherals
# (SCB, NVIC, cpu instructions) come from hal/stm32f7, which has them.
add_library(hmcl_hal_mps2 INTERFACE)
add_library(hmcl::hal_mps2 ALIAS hmcl_hal_mps2)
target_include_directories(hmcl_hal_mps2 INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/mps2/include)
target_link_libraries(hmcl_hal_mps2 INTERFACE hmcl::hal hmcl::hal_stm32f7)

if(NOT CMAKE_CROSSCOMPILING)
  # Fakes implementing the same concepts, for host tests.
  add_library(hmcl_hal_host INTERFACE)
  add_library(hmcl::hal_host ALIAS hmcl_hal_host)
  target_include_directories(hmcl_hal_host INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/host/include)
  target_link_libraries(hmcl_hal_host INTERFACE hmcl::hal)
endif()
