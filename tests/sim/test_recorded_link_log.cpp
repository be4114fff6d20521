// A link log the QEMU firmware recorded (pv, 3 s, protocol version 2) is
// kept in tests/data/: every refactor of the core, the protocol or the
// firmware must still replay it bit for bit. The log was recorded before the
// code was reorganised into one schema and one frame list (docs/architecture.md).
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
