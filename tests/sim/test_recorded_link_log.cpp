// A link log the QEMU firmware recorded (pv, 3 s, protocol version 2) is
// kept in tests/data/: every refactor of the core, the protocol or the
// firmware must still replay it bit for bit. Recorded again when the safe
// state began to vent in order (docs/control.md §7), which changes the pv
// run's first period, before its start:
//   hmcl-sim --scenario pv --duration 3 --set summary_beats=1 --target qemu
//            --log tests/data/pv-qemu-protocol2.log
#include <gtest/gtest.h>

#include <string>

#include "cli_test_support.hpp"

namespace {

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

TEST(RecordedLinkLog, ReplaysBitForBitThroughTodaysCore) {
  const std::string log = std::string(HMCL_SOURCE_DIR) + "/tests/data/pv-qemu-protocol2.log";
  const auto r = hmcl::test::run_tool("hmcl-replay", log + " --check --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto verbose = hmcl::test::run_tool("hmcl-replay", log + " --check");
  EXPECT_TRUE(contains(verbose.output, "3000 periods replayed, 3000 ValveCommands compared, 0 differ; 0 bad frames"))
      << verbose.output;
  EXPECT_TRUE(contains(verbose.output, "every ValveCommand equals the core's replay, bit for bit")) << verbose.output;
}

}  // namespace
