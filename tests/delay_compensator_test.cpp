// Delay compensation (thesis 5.4): the prediction flies the commands already sent, each from the
// time it takes effect, over the session's measured latency.
#include <gtest/gtest.h>

#include <limits>

#include "server/mppi/delay_compensator.hpp"
#include "tests/support/test_factories.hpp"

namespace mppi {
namespace {

TEST(DelayCompensator, WithoutLatencyOrCommandsTheMeasuredStateStands) {
  const auto model = test::thesisModel();
  DelayCompensator d;
  const core::State x = test::stateAt({1.0f, 2.0f, 3.0f});
  EXPECT_EQ(d.predict(model, x, 1.0, 0.01f, 0.01f).position.z, 3.0f);  // no latency known
  d.reportLatency(0.02);
  EXPECT_EQ(d.predict(model, x, 1.0, 0.01f, 0.01f).position.z, 3.0f);  // no command sent yet
}

TEST(DelayCompensator, FliesTheCommandsInFlightFromWhenEachTakesEffect) {
  const auto model = test::thesisModel();
  DelayCompensator d;
  d.reportLatency(0.02);
  const core::Control climb{model.hover_thrust + 3.0f, {}}, fall{model.hover_thrust - 3.0f, {}};
  d.commandSent(0.98, fall);   // takes effect at 1.00
  d.commandSent(0.99, climb);  // at 1.01
  const core::State x = test::stateAt({0.0f, 0.0f, 5.0f});
  const core::State predicted = d.predict(model, x, 1.00, 0.01f, 0.01f);
  // By hand: 10 ms of `fall`, then 10 ms of `climb`.
  const core::State expected = core::step(model, core::step(model, x, fall, 0.01f), climb, 0.01f);
  EXPECT_NEAR(predicted.position.z, expected.position.z, 1e-6f);
  EXPECT_NEAR(predicted.velocity.z, expected.velocity.z, 1e-6f);
  EXPECT_NE(predicted.velocity.z, 0.0f);
}

TEST(DelayCompensator, RatesAreReachedAsTheRolloutsAssumeOverThePredictionStep) {
  const auto model = test::thesisModel();
  DelayCompensator d;
  d.reportLatency(0.02);
  const core::Control roll{model.hover_thrust, {2.0f, 0.0f, 0.0f}};
  d.commandSent(0.98, roll);
  const core::State x = test::stateAt({0.0f, 0.0f, 5.0f});
  // A 0.1 s prediction step: by hand, two 10 ms steps each holding the torque that Eq. 2.14
  // asks for to reach the commanded rate in 0.1 s from where the rate is.
  core::State expected = x;
  for (int i = 0; i < 2; ++i) {
    const core::FeasibleInput in = core::feasibleInput(model, expected, roll, 0.1f);
    expected = core::rk4Step<float>(model, expected, in.thrust, in.torque, 0.01f);
  }
  const core::State predicted = d.predict(model, x, 1.00, 0.01f, 0.1f);
  EXPECT_NEAR(predicted.body_rate.x, expected.body_rate.x, 1e-6f);
  EXPECT_NEAR(predicted.orientation.x, expected.orientation.x, 1e-6f);
  EXPECT_GT(predicted.body_rate.x, 0.2f);  // on its way: about a fifth of 2 rad/s after 20 ms
  EXPECT_LT(predicted.body_rate.x, 0.6f);
  // Over the 10 ms steps themselves the rate snaps to the command (the ideal plant's response).
  EXPECT_NEAR(d.predict(model, x, 1.00, 0.01f, 0.01f).body_rate.x, 2.0f, 0.05f);
}

TEST(DelayCompensator, TheLatencyIsTheRunningMeanOfReportsElseTheSolveTime) {
  DelayCompensator d;
  d.reportSolveTime(0.002);
  EXPECT_NEAR(d.expectedLatency(), 0.002, 1e-12);
  d.reportLatency(0.03);
  EXPECT_NEAR(d.expectedLatency(), 0.03, 1e-12);  // reports win over the solve time
  d.reportLatency(0.05);
  EXPECT_NEAR(d.expectedLatency(), 0.9 * 0.03 + 0.1 * 0.05, 1e-12);
  d.reportLatency(7.0);  // capped
  EXPECT_LE(d.expectedLatency(), DelayCompensator::kMaxLatencyS);
  d.reportLatency(-1.0);  // ignored
  d.reportLatency(std::numeric_limits<double>::quiet_NaN());
  EXPECT_GT(d.expectedLatency(), 0.0);
}

TEST(DelayCompensator, StampsThatGoBackStartAFreshHistory) {
  const auto model = test::thesisModel();
  DelayCompensator d;
  d.reportLatency(0.02);
  d.commandSent(5.00, core::Control{model.hover_thrust + 3.0f, {}});
  d.commandSent(0.00, core::hoverControl(model));  // a new clock: only this one is known
  const core::State x = test::stateAt({0.0f, 0.0f, 5.0f});
  const core::State predicted = d.predict(model, x, 0.01, 0.01f, 0.01f);
  EXPECT_NEAR(predicted.velocity.z, 0.0f, 1e-4f);  // hovered, not climbed
}

}  // namespace
}  // namespace mppi
