// What --target names (host, qemu, serial:DEVICE[@BAUD]), read from the
// command line; the links themselves are qemu_link.cpp and serial_port_link.cpp.
#include "hmcl/sim/drive/target_link.hpp"

#include <charconv>
#include <stdexcept>

namespace hmcl::sim {

TargetSpec parse_target(const std::string& text) {
  TargetSpec spec;
  if (text == "host") return spec;
  if (text == "qemu") {
    spec.kind = TargetSpec::Kind::qemu;
    return spec;
  }
  const std::string prefix = "serial:";
  if (text.rfind(prefix, 0) == 0) {
    spec.kind = TargetSpec::Kind::serial;
    std::string rest = text.substr(prefix.size());
    const std::size_t at = rest.rfind('@');
    if (at != std::string::npos) {
      const std::string baud = rest.substr(at + 1);
      std::uint32_t value = 0;
      const auto [end, ec] = std::from_chars(baud.data(), baud.data() + baud.size(), value);
      if (ec != std::errc() || end != baud.data() + baud.size() || value == 0) {
        throw std::invalid_argument("--target serial:PATH@BAUD: '" + baud + "' is not a baud rate");
      }
      spec.serial_baud = value;
      rest = rest.substr(0, at);
    }
    if (rest.empty()) throw std::invalid_argument("--target serial: needs a device, e.g. serial:/dev/ttyACM0");
    spec.serial_device = rest;
    return spec;
  }
  throw std::invalid_argument("--target must be host, qemu or serial:DEVICE[@BAUD], got '" + text + "'");
}

}  // namespace hmcl::sim
