// ARM semihosting (QEMU with `-semihosting-config enable=on,target=native`):
// the exit status of the test images and the fault path, and the host
// files of the emulated board's fast lockstep link (semihosting_link.hpp).
// Semihosting for AArch32 (ARM IHI 0098B): the operation number in r0, its
// argument (a value, or the address of a parameter block) in r1, then
// `BKPT 0xAB` in Thumb state; the result comes back in r0. Without a
// debugger or QEMU attached, BKPT escalates to a HardFault, so a board
// build never uses this.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace hmcl::mps2::semihosting {

inline constexpr std::uint32_t kSysOpen = 0x01;
inline constexpr std::uint32_t kSysWrite = 0x05;
inline constexpr std::uint32_t kSysRead = 0x06;
inline constexpr std::uint32_t kSysGetCmdline = 0x15;
inline constexpr std::uint32_t kSysExit = 0x18;
inline constexpr std::uint32_t kApplicationExit = 0x20026;       // ADP_Stopped_ApplicationExit: status 0
inline constexpr std::uint32_t kRunTimeErrorUnknown = 0x20023;   // ADP_Stopped_RunTimeErrorUnknown: status 1

// SYS_OPEN's modes are fopen()'s, by index: 1 "rb", 5 "wb".
inline constexpr std::uint32_t kOpenReadBinary = 1;
inline constexpr std::uint32_t kOpenWriteBinary = 5;

inline std::uint32_t call(std::uint32_t operation, std::uintptr_t argument) {
  std::uint32_t result = 0;
  asm volatile(
      "mov r0, %1 \n"
      "mov r1, %2 \n"
      "bkpt 0xab  \n"
      "mov %0, r0 \n"
      : "=r"(result)
      : "r"(operation), "r"(argument)
      : "r0", "r1", "memory");
  return result;
}

[[noreturn]] inline void exit_with_reason(std::uint32_t reason) {
  // SYS_EXIT takes the stop reason itself in r1; QEMU exits with status 0 for
  // ADP_Stopped_ApplicationExit and 1 for any other reason.
  (void)call(kSysExit, reason);
  for (;;) {
  }
}

// QEMU's exit status: 0 if `success`, else 1.
[[noreturn]] inline void exit(bool success) { exit_with_reason(success ? kApplicationExit : kRunTimeErrorUnknown); }

// A host file's handle, or -1 when it cannot be opened. `path` must be
// followed by a NUL (QEMU reads it as a C string of the given length).
inline std::int32_t open(std::string_view path, std::uint32_t mode) {
  const std::uintptr_t block[3] = {reinterpret_cast<std::uintptr_t>(path.data()), mode, path.size()};
  return static_cast<std::int32_t>(call(kSysOpen, reinterpret_cast<std::uintptr_t>(block)));
}

// SYS_WRITE: every byte, or fewer when the host file failed. Returns how
// many were written (the call returns how many were not).
inline std::size_t write(std::int32_t handle, std::span<const std::uint8_t> bytes) {
  const std::uintptr_t block[3] = {static_cast<std::uintptr_t>(handle), reinterpret_cast<std::uintptr_t>(bytes.data()),
                                   bytes.size()};
  return bytes.size() - call(kSysWrite, reinterpret_cast<std::uintptr_t>(block));
}

// SYS_READ: under QEMU a host read(), which waits until some bytes are
// there. Returns how many it read; 0 means the end of the file (for a
// FIFO: the host closed its end).
inline std::size_t read(std::int32_t handle, std::span<std::uint8_t> buffer) {
  const std::uintptr_t block[3] = {static_cast<std::uintptr_t>(handle), reinterpret_cast<std::uintptr_t>(buffer.data()),
                                   buffer.size()};
  return buffer.size() - call(kSysRead, reinterpret_cast<std::uintptr_t>(block));
}

// SYS_GET_CMDLINE: QEMU's `-semihosting-config ...,arg=A,arg=B` as "A B",
// NUL-terminated in `buffer`. Returns its length, or -1 when it does not fit.
inline std::int32_t command_line(std::span<char> buffer) {
  std::uintptr_t block[2] = {reinterpret_cast<std::uintptr_t>(buffer.data()), buffer.size()};
  if (call(kSysGetCmdline, reinterpret_cast<std::uintptr_t>(block)) != 0) return -1;
  return static_cast<std::int32_t>(block[1]);
}

}  // namespace hmcl::mps2::semihosting
