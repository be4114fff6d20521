// The core's control step plugs into the application through CoreController.
#include <gtest/gtest.h>

#include "firmware/core_controller.hpp"
#include "firmware_test_support.hpp"

namespace hmcl::firmware::testing {
namespace {

static_assert(Controller<CoreController<float>>, "the MCU instantiation");
static_assert(Controller<CoreController<double>>, "the host's double instantiation");

TEST(CoreController, RunsInTheApplicationAndHoldsTheSafeStateBeforeStart) {
  Fakes<CoreController<float>> fakes;
  Fakes<CoreController<float>>::App app{fakes.hardware(), control::ControlConfig<float>{}, rig_config(1000)};
  app.begin();
  fakes.adc.publish({1000, 1100, 1200, 1300, 1400, 1500, 1600});
  fakes.tick.fire();
  ASSERT_TRUE(app.poll());
  EXPECT_EQ(fakes.valves.applied(), boards::stm32f746g_disco::kSafeValveCodes);
  EXPECT_EQ(fakes.watchdog.feeds(), 1);
  const auto frames = messages_of<telemetry::ValveCommand>(decode_all(fakes.link.sent_frames()));
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_NE(frames[0].status & telemetry::status_bits::kSafeState, 0);
}

}  // namespace
}  // namespace hmcl::firmware::testing
