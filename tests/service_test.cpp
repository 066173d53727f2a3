// The control service on loopback: flights through the real client, bad input, several sessions.
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <thread>

#include "client/control_client.hpp"
#include "client/failover_session.hpp"
#include "proto/wire/wire.hpp"
#include "server/service/backend_registry.hpp"
#include "server/service/control_service.hpp"
#include "server/service/live_primitive_source.hpp"
#include "sim_client/flight_runner.hpp"
#include "sim_client/ideal_simulator.hpp"
#include "tests/support/control_service_harness.hpp"
#include "tests/support/hand_flight.hpp"

namespace mppi {
namespace {

/// A session of K=64 towards a waypoint 1 m from where it hovers, and that hover state.
v1::ControlRequest hoverConfig() {
  v1::ControlRequest req;
  auto* c = req.mutable_config();
  c->set_preset("thesis-sim");
  c->mutable_settings()->set_rollouts(64);
  auto* w = c->add_waypoints_m();
  w->set_x(1.0);
  w->set_z(2.0);
  return req;
}
v1::ControlRequest hoverState() {
  v1::ControlRequest req;
  auto* s = req.mutable_state();
  s->mutable_position_m()->set_z(2.0);
  s->mutable_orientation()->set_w(1.0);
  s->mutable_velocity_m_s();
  s->mutable_body_rate_rad_s();
  return req;
}

class ControlServiceTest : public ::testing::Test {
 protected:
  /// Sends the messages on one stream, closes it and returns the final status.
  grpc::Status exchange(const std::vector<v1::ControlRequest>& messages, int* commands = nullptr,
                        std::vector<v1::Command>* received_commands = nullptr) {
    auto stub = v1::ControlService::NewStub(channel_);
    grpc::ClientContext ctx;
    auto stream = stub->Control(&ctx);
    v1::ControlResponse r;
    int received = 0;
    for (const auto& m : messages) {
      if (!stream->Write(m)) break;
      if (!stream->Read(&r)) break;
      if (r.has_command()) ++received;
      if (r.has_command() && received_commands != nullptr) received_commands->push_back(r.command());
    }
    stream->WritesDone();
    while (stream->Read(&r)) {
    }
    if (commands != nullptr) *commands = received;
    return stream->Finish();
  }

  static v1::ControlRequest config() { return hoverConfig(); }
  static v1::ControlRequest state() { return hoverState(); }

  test::ControlServiceHarness harness_;
  service::ControlService* const service_ = &harness_.service;
  service::ServiceMetrics& metrics_ = harness_.metrics;
  std::shared_ptr<grpc::Channel>& channel_ = harness_.channel;
};

TEST_F(ControlServiceTest, FliesAFiveWaypointTrackPassingEveryWaypoint) {
  core::TrackGeneratorParams gen;
  gen.waypoints = 5;
  const core::Track track = core::generateTrack(gen, 11);
  sim::FlightResult result;
  std::string error;
  ASSERT_TRUE(sim::flyTrack(channel_, track, sim::FlightOptions{}, 1, &result, &error)) << error;
  EXPECT_TRUE(result.success) << result.waypoints_passed << "/" << result.waypoints_total;
  EXPECT_EQ(result.failsafe_steps, 0);
  EXPECT_GT(result.distance_m, 10.0);
}

TEST_F(ControlServiceTest, SeveralSessionsAtOnceAllFinish) {
  core::TrackGeneratorParams gen;
  gen.waypoints = 3;
  std::vector<std::thread> flights;
  std::vector<sim::FlightResult> results(3);
  std::vector<std::string> errors(3);
  std::vector<int> ok(3, 0);
  for (int i = 0; i < 3; ++i)
    flights.emplace_back([&, i] {
      sim::FlightOptions options;
      options.settings.rollouts = 256 + 128 * i;  // sessions differ in K
      options.overrides = {"rollouts"};
      ok[i] = sim::flyTrack(channel_, core::generateTrack(gen, 20 + i), options, 1, &results[i], &errors[i]);
    });
  for (auto& t : flights) t.join();
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE(ok[i]) << errors[i];
    EXPECT_TRUE(results[i].success) << "session " << i;
  }
}

TEST_F(ControlServiceTest, CommandsEchoTheSequenceAndCarryAValidityHorizon) {
  grpc::Status open_status;
  auto stream = client::ControlStream::open(channel_, config().config(), nullptr, &open_status);
  ASSERT_TRUE(stream) << open_status.error_message();
  for (std::uint64_t seq : {7u, 8u, 42u}) {
    v1::DroneState s = state().state();
    s.set_sequence(seq);
    s.set_stamp_ns(static_cast<std::int64_t>(seq) * 10000000);
    ASSERT_TRUE(stream->send(s));
    const auto cmd = stream->receive(std::chrono::seconds(5));
    ASSERT_TRUE(cmd);
    EXPECT_EQ(cmd->sequence(), seq);
    EXPECT_EQ(cmd->status(), v1::COMMAND_STATUS_OK);
    EXPECT_GT(cmd->valid_for_s(), 0.0);
    EXPECT_GT(cmd->solve_duration_s(), 0.0);
    EXPECT_GT(cmd->collective_thrust_n(), 0.0);
  }
  EXPECT_TRUE(stream->close().ok());
}

TEST_F(ControlServiceTest, CapabilitiesListPresetsBackendsAndDefaults) {
  v1::GetCapabilitiesResponse caps;
  ASSERT_TRUE(client::getCapabilities(*channel_, &caps).ok());
  ASSERT_EQ(caps.presets_size(), 2);
  EXPECT_EQ(caps.presets(0).name(), "thesis-sim");
  EXPECT_EQ(caps.presets(1).name(), "mrs-x500");
  EXPECT_EQ(caps.default_backend(), "cpu");
  EXPECT_EQ(caps.default_settings().rollouts(), core::MppiSettings{}.rollouts);
  EXPECT_EQ(caps.max_rollouts(), static_cast<int>(core::settingSpec("rollouts").max));
}

// A preset comes with the settings that fly it: mrs-x500 starts from thesis Table 5.7 (the server's
// defaults fit the agile thesis-sim drone and fly the x500 into the ground); a session's own
// settings still win.
TEST_F(ControlServiceTest, PresetsComeWithTheirOwnSettingsAndSessionsOverrideThem) {
  v1::GetCapabilitiesResponse caps;
  ASSERT_TRUE(client::getCapabilities(*channel_, &caps).ok());
  ASSERT_EQ(caps.preset_settings().count("mrs-x500"), 1u);
  const v1::ControllerSettings& x500 = caps.preset_settings().at("mrs-x500");
  EXPECT_NEAR(x500.step_s(), 0.1, 1e-6);
  EXPECT_NEAR(x500.control_period_s(), 0.01, 1e-6);
  EXPECT_NEAR(x500.waypoint_distance_weight(), 100.0, 1e-6);
  EXPECT_NEAR(x500.waypoint_radius_m(), 1.0, 1e-6);
  // Beyond Table 5.7: the x500's own horizon, lambda, leash and nominal tail
  // (docs/realistic-plant.md).
  EXPECT_EQ(x500.horizon_steps(), 10);
  EXPECT_NEAR(x500.lambda(), 10.0, 1e-6);
  EXPECT_NEAR(x500.reference_max_lead_m(), 3.0, 1e-6);
  EXPECT_EQ(x500.input_init(), v1::INPUT_INIT_REPEAT_LAST);
  EXPECT_EQ(caps.preset_settings().at("thesis-sim").horizon_steps(), caps.default_settings().horizon_steps());

  v1::ControlRequest req = config();
  req.mutable_config()->set_preset("mrs-x500");
  req.mutable_config()->mutable_settings()->clear_rollouts();
  req.mutable_config()->mutable_settings()->set_horizon_steps(12);  // the session's own
  v1::SessionAccepted accepted;
  grpc::Status status;
  auto stream = client::ControlStream::open(channel_, req.config(), &accepted, &status);
  ASSERT_TRUE(stream) << status.error_message();
  EXPECT_EQ(accepted.settings().horizon_steps(), 12);
  EXPECT_NEAR(accepted.settings().step_s(), 0.1, 1e-6);
  EXPECT_EQ(accepted.settings().rollouts(), 512);
  EXPECT_NEAR(accepted.settings().waypoint_distance_weight(), 100.0, 1e-6);
  EXPECT_TRUE(stream->close().ok());
}

// Issue 13 end to end: the x500 on the realistic plant (motor lag, drag, rate controller, mixer:
// not the controller's model), with estimation noise, flies a whole evaluation track with its
// preset's settings.
TEST_F(ControlServiceTest, TheX500FliesTheRealisticPlantWithItsPresetSettings) {
  const core::Track track = core::loadTrack(std::string(MPPI_SOURCE_DIR) + "/data/tracks/eval-1.json");
  sim::FlightOptions options;
  options.preset = "mrs-x500";
  options.plant.kind = sim::PlantKind::kRealistic;
  options.plant.airframe = sim::loadAirframe(std::string(MPPI_SOURCE_DIR) + "/data/airframes/mrs-x500.json");
  options.plant.estimation_noise = 1.0f;
  sim::FlightResult result;
  std::string error;
  ASSERT_TRUE(sim::flyTrack(channel_, track, options, 1, &result, &error)) << error;
  EXPECT_TRUE(result.success) << result.waypoints_passed << "/" << result.waypoints_total << " " << result.crash;
  EXPECT_EQ(result.failsafe_steps, 0);
}

// ---- bad input: every status code the boundary gives -------------------------------------------

void expectStatus(const grpc::Status& st, grpc::StatusCode code, const std::string& field) {
  EXPECT_EQ(st.error_code(), code) << st.error_message();
  EXPECT_NE(st.error_message().find(field), std::string::npos) << st.error_message();
}

// Thesis 5.4: with 50 ms between a state and its command taking effect, the controller that
// optimises from the state predicted over the reported latency flies the track as without
// latency (lockstep: the latency is simulated time, not this machine's).
TEST_F(ControlServiceTest, DelayCompensationFliesThroughCommandLatency) {
  const core::Track track = core::loadTrack(std::string(MPPI_SOURCE_DIR) + "/data/tracks/eval-2.json");
  sim::FlightOptions options;
  options.plant.latency_s = 0.05f;
  options.settings.delay_compensation = core::DelayCompensation::kPredict;
  options.overrides = {"delay_compensation"};
  sim::FlightResult result;
  std::string error;
  ASSERT_TRUE(sim::flyTrack(channel_, track, options, 1, &result, &error)) << error;
  EXPECT_TRUE(result.success) << result.waypoints_passed << "/" << result.waypoints_total << " " << result.crash;
}

TEST_F(ControlServiceTest, AReportedLatencyOutOfRangeIsInvalid) {
  for (double bad : {-0.1, 11.0, std::numeric_limits<double>::infinity()}) {
    v1::ControlRequest s = state();
    s.mutable_state()->set_command_latency_s(bad);
    expectStatus(exchange({config(), s}), grpc::StatusCode::INVALID_ARGUMENT, "state.command_latency_s");
  }
}

TEST_F(ControlServiceTest, StateBeforeConfigIsFailedPrecondition) {
  expectStatus(exchange({state()}), grpc::StatusCode::FAILED_PRECONDITION, "config");
}

TEST_F(ControlServiceTest, SecondConfigIsFailedPrecondition) {
  expectStatus(exchange({config(), config()}), grpc::StatusCode::FAILED_PRECONDITION, "already configured");
}

TEST_F(ControlServiceTest, CancelledSolvesEndTheSessionUnavailableWithoutACommand) {
  // What shutdown does (SIGTERM): CPU solves stop at their next chunk of rollouts and the
  // session ends with UNAVAILABLE, so a long solve cannot hold the exit past the unit's timeout.
  int commands = -1;
  EXPECT_TRUE(exchange({config(), state()}, &commands).ok());
  EXPECT_EQ(commands, 1);
  harness_.backends.cancelSolves();
  expectStatus(exchange({config(), state(), state()}, &commands), grpc::StatusCode::UNAVAILABLE, "shutting down");
  EXPECT_EQ(commands, 0);
}

TEST(ControlServiceLimits, ASessionOlderThanMaxSessionSEndsDeadlineExceededAtItsNextState) {
  service::ServiceOptions options;
  options.admission.max_session_s = 1e-9;  // every state comes later than this after the config
  test::ControlServiceHarness harness(options);
  const v1::ControlRequest config = hoverConfig(), state = hoverState();
  auto stub = v1::ControlService::NewStub(harness.channel);
  grpc::ClientContext ctx;
  auto stream = stub->Control(&ctx);
  v1::ControlResponse r;
  ASSERT_TRUE(stream->Write(config));
  ASSERT_TRUE(stream->Read(&r));
  EXPECT_TRUE(r.has_accepted());
  stream->Write(state);
  int commands = 0;
  while (stream->Read(&r)) commands += r.has_command();
  expectStatus(stream->Finish(), grpc::StatusCode::DEADLINE_EXCEEDED, "max_session_s");
  EXPECT_EQ(commands, 0);
}

TEST_F(ControlServiceTest, EmptyWaypointsAreInvalid) {
  auto c = config();
  c.mutable_config()->clear_waypoints_m();
  expectStatus(exchange({c}), grpc::StatusCode::INVALID_ARGUMENT, "config.waypoints_m");
}

TEST_F(ControlServiceTest, NonFiniteWaypointIsInvalid) {
  auto c = config();
  c.mutable_config()->add_waypoints_m()->set_y(std::numeric_limits<double>::quiet_NaN());
  expectStatus(exchange({c}), grpc::StatusCode::INVALID_ARGUMENT, "config.waypoints_m[1]");
}

TEST_F(ControlServiceTest, OutOfRangeSettingsAreInvalid) {
  auto c = config();
  c.mutable_config()->mutable_settings()->set_rollouts(0);
  expectStatus(exchange({c}), grpc::StatusCode::INVALID_ARGUMENT, "settings.rollouts");
  c = config();
  c.mutable_config()->mutable_settings()->set_horizon_steps(100000);
  expectStatus(exchange({c}), grpc::StatusCode::INVALID_ARGUMENT, "settings.horizon_steps");
  c = config();
  c.mutable_config()->mutable_settings()->set_lambda(std::numeric_limits<double>::infinity());
  expectStatus(exchange({c}), grpc::StatusCode::INVALID_ARGUMENT, "settings.lambda");
}

TEST_F(ControlServiceTest, UnknownPresetBadModelAndUnknownBackendAreInvalid) {
  auto c = config();
  c.mutable_config()->set_preset("no-such-drone");
  expectStatus(exchange({c}), grpc::StatusCode::INVALID_ARGUMENT, "config.preset");
  c = config();
  c.mutable_config()->mutable_model()->set_mass_kg(1.0);  // arm length etc. missing
  expectStatus(exchange({c}), grpc::StatusCode::INVALID_ARGUMENT, "config.model.arm_length_m");
  c = config();
  c.mutable_config()->set_backend("tpu");
  expectStatus(exchange({c}), grpc::StatusCode::INVALID_ARGUMENT, "config.backend");
  // A model named like a preset would fly the preset's primitives: only with its parameters.
  core::DroneParameters lookalike = *core::findDronePreset("thesis-sim");
  c = config();
  wire::toProto(lookalike, c.mutable_config()->mutable_model());
  int commands = 0;
  EXPECT_TRUE(exchange({c, state()}, &commands).ok());
  EXPECT_EQ(commands, 1);
  lookalike.mass_kg *= 1.5f;
  wire::toProto(lookalike, c.mutable_config()->mutable_model());
  expectStatus(exchange({c, state()}), grpc::StatusCode::INVALID_ARGUMENT,
               "config.model.name: 'thesis-sim' is a preset's name");
}

// Valid-looking input the rollouts cannot integrate is refused by name, never INTERNAL
// ("controller failure: MPPI produced a non-finite plan") mid-flight.
TEST_F(ControlServiceTest, AModelOrAStateTheRolloutsCannotIntegrateIsInvalid) {
  // Every parameter in range, yet not finite at its own limits: a 10 m arm, 1e5 N rotors and an
  // axis of 1e-6 kg m^2.
  core::DroneParameters odd = *core::findDronePreset("thesis-sim");
  odd.name = "odd";
  odd.arm_length_m = 10.0f;
  odd.rotor_thrust_max_n = 1e5f;
  odd.inertia_kg_m2 = {1e-6f, 1e4f, 1e4f};
  auto c = config();
  wire::toProto(odd, c.mutable_config()->mutable_model());
  expectStatus(exchange({c, state()}), grpc::StatusCode::INVALID_ARGUMENT, "config.model: its dynamics");
  // Principal moments that break the triangle inequality are no rigid body.
  odd = *core::findDronePreset("thesis-sim");
  odd.name = "odd";
  odd.inertia_kg_m2 = {1e-6f, 1e-6f, 1e-2f};
  wire::toProto(odd, c.mutable_config()->mutable_model());
  expectStatus(exchange({c, state()}), grpc::StatusCode::INVALID_ARGUMENT, "config.model.inertia_kg_m2: no entry");
  // An x500 (steps of 0.1 s) measured spinning at 75 rad/s about z.
  c = config();
  c.mutable_config()->set_preset("mrs-x500");
  c.mutable_config()->mutable_settings()->clear_rollouts();
  auto spinning = state();
  spinning.mutable_state()->mutable_body_rate_rad_s()->set_z(75.0);
  int commands = 0;
  expectStatus(exchange({c, state(), spinning}, &commands), grpc::StatusCode::INVALID_ARGUMENT,
               "state.body_rate_rad_s: 75 rad/s turns the body 7.5 rad");
  EXPECT_EQ(commands, 1);
}

TEST_F(ControlServiceTest, BadObstacleIsInvalid) {
  auto c = config();
  c.mutable_config()->add_obstacles()->set_radius_m(-1.0);
  expectStatus(exchange({c}), grpc::StatusCode::INVALID_ARGUMENT, "config.obstacles[0].radius_m");
  // Shapes of no size: a cylinder of no height, a box whose bounds differ only beyond float.
  c = config();
  auto* flat = c.mutable_config()->add_obstacles();
  flat->set_radius_m(1.0);
  flat->set_z_min_m(3.0);
  flat->set_z_max_m(3.0);
  expectStatus(exchange({c}), grpc::StatusCode::INVALID_ARGUMENT, "config.obstacles[0].z_max_m must be above z_min_m");
  c = config();
  auto* thin = c.mutable_config()->add_box_obstacles();
  thin->mutable_min_m()->set_x(1.0);
  thin->mutable_max_m()->set_x(1.0 + 1e-12);
  thin->mutable_max_m()->set_y(1.0);
  thin->mutable_max_m()->set_z(1.0);
  expectStatus(exchange({c}), grpc::StatusCode::INVALID_ARGUMENT, "min_m must be below max_m on every axis");
  c = config();
  c.mutable_config()->add_obstacles()->set_radius_m(1.0);  // z 0 and 0: unbounded, fine
  int commands = 0;
  EXPECT_TRUE(exchange({c, state()}, &commands).ok());
  EXPECT_EQ(commands, 1);
}

TEST_F(ControlServiceTest, NonUnitQuaternionIsInvalid) {
  auto s = state();
  s.mutable_state()->mutable_orientation()->set_x(0.5);
  int commands = 0;
  expectStatus(exchange({config(), state(), s}, &commands), grpc::StatusCode::INVALID_ARGUMENT, "state.orientation");
  EXPECT_EQ(commands, 1);  // the good state before it was answered
}

TEST_F(ControlServiceTest, NonFiniteOrMissingStateFieldsAreInvalid) {
  auto s = state();
  s.mutable_state()->mutable_velocity_m_s()->set_x(std::numeric_limits<double>::infinity());
  expectStatus(exchange({config(), s}), grpc::StatusCode::INVALID_ARGUMENT, "state.velocity_m_s");
  s = state();
  s.mutable_state()->clear_position_m();
  expectStatus(exchange({config(), s}), grpc::StatusCode::INVALID_ARGUMENT, "position_m");
}

// Finite but huge (or tiny, subnormal, negative-zero) values used to pass validation and come
// back as NaN commands marked OK. Every numeric state field and the config fields that did it:
// each is either refused by name with INVALID_ARGUMENT or answered with a finite command.
TEST_F(ControlServiceTest, ExtremeInputsNeverYieldANonFiniteCommand) {
  const double values[] = {1e8, -1e8, 1e20, 1e39, 1e300, 1e-30, 4.9e-324, -0.0};
  using Setter = void (*)(v1::DroneState*, double);
  const std::vector<std::pair<const char*, Setter>> fields = {
      {"position_m.x", [](v1::DroneState* s, double v) { s->mutable_position_m()->set_x(v); }},
      {"position_m.z", [](v1::DroneState* s, double v) { s->mutable_position_m()->set_z(v); }},
      {"velocity_m_s.y", [](v1::DroneState* s, double v) { s->mutable_velocity_m_s()->set_y(v); }},
      {"body_rate_rad_s.x", [](v1::DroneState* s, double v) { s->mutable_body_rate_rad_s()->set_x(v); }},
      {"body_rate_rad_s.z", [](v1::DroneState* s, double v) { s->mutable_body_rate_rad_s()->set_z(v); }},
      {"orientation.x", [](v1::DroneState* s, double v) { s->mutable_orientation()->set_x(v); }},
  };
  auto finiteCommand = [](const v1::Command& c) {
    return std::isfinite(c.collective_thrust_n()) && std::isfinite(c.body_rate_rad_s().x()) &&
           std::isfinite(c.body_rate_rad_s().y()) && std::isfinite(c.body_rate_rad_s().z()) &&
           std::isfinite(c.throttle());
  };
  for (const auto& [name, set] : fields) {
    for (double v : values) {
      auto bad = state();
      set(bad.mutable_state(), v);
      std::vector<v1::Command> commands;
      const grpc::Status st = exchange({config(), state(), bad, state(), state()}, nullptr, &commands);
      EXPECT_TRUE(st.ok() || st.error_code() == grpc::StatusCode::INVALID_ARGUMENT) << name << " = " << v;
      if (!st.ok()) {
        EXPECT_NE(st.error_message().find("state."), std::string::npos) << st.error_message();
      }
      for (const auto& c : commands) EXPECT_TRUE(finiteCommand(c)) << name << " = " << v;
    }
  }
  // The config values of the report: a tracking weight of 1e38, a waypoint at 1e39, an inertia of 1e-30.
  auto c = config();
  c.mutable_config()->mutable_settings()->set_tracking_position_weight(1e38);
  expectStatus(exchange({c, state()}), grpc::StatusCode::INVALID_ARGUMENT, "settings.tracking_position_weight");
  c = config();
  c.mutable_config()->mutable_waypoints_m(0)->set_x(1e39);
  expectStatus(exchange({c, state()}), grpc::StatusCode::INVALID_ARGUMENT, "config.waypoints_m[0]");
  c = config();
  auto* m = c.mutable_config()->mutable_model();
  // The thesis drone's parameters with a tiny inertia.
  m->set_mass_kg(0.85);
  m->set_arm_length_m(0.15);
  m->set_torque_constant_m(0.05);
  m->mutable_inertia_kg_m2()->set_x(1e-30);
  m->mutable_inertia_kg_m2()->set_y(0.001);
  m->mutable_inertia_kg_m2()->set_z(0.0017);
  m->set_rotor_thrust_max_n(6.88);
  m->set_body_rate_xy_max_rad_s(15);
  m->set_body_rate_z_max_rad_s(0.3);
  expectStatus(exchange({c, state()}), grpc::StatusCode::INVALID_ARGUMENT, "config.model.inertia_kg_m2");
}

// Issue 12's sweep: every numeric field of a full config (drone model, every setting, waypoints,
// an obstacle of each shape) and of a state, found by protobuf reflection, set in turn to huge,
// tiny, subnormal, NaN, +-Inf and -0 (integers: their extremes, 0 and -1). Each session is either
// refused (INVALID_ARGUMENT, or RESOURCE_EXHAUSTED by admission) or answered with finite commands.
namespace {
using google::protobuf::FieldDescriptor;
using google::protobuf::Message;

struct NumericField {
  std::string path;
  std::function<void(Message*, double)> set;  ///< integers get the extremes by the value's sign
};

void collectNumericFields(const Message& m, const std::string& prefix, std::vector<std::string>* fields) {
  const auto* d = m.GetDescriptor();
  const auto* r = m.GetReflection();
  for (int i = 0; i < d->field_count(); ++i) {
    const FieldDescriptor* f = d->field(i);
    const std::string name = prefix + f->name();
    if (f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
      if (f->is_repeated()) {
        for (int k = 0; k < r->FieldSize(m, f); ++k)
          collectNumericFields(r->GetRepeatedMessage(m, f, k), name + "[" + std::to_string(k) + "].", fields);
      } else if (r->HasField(m, f)) {
        collectNumericFields(r->GetMessage(m, f), name + ".", fields);
      }
    } else if (!f->is_repeated() && f->cpp_type() != FieldDescriptor::CPPTYPE_STRING &&
               f->cpp_type() != FieldDescriptor::CPPTYPE_BOOL && f->cpp_type() != FieldDescriptor::CPPTYPE_ENUM) {
      fields->push_back(name);
    }
  }
}

/// Sets the numeric field at `path` ("a.b[1].c") of `m` to `v` (integers: INT_MAX-like for
/// v > 1, the minimum for v < -1, else v truncated).
void setNumericField(Message* m, const std::string& path, double v) {
  size_t start = 0;
  for (;;) {
    const size_t dot = path.find('.', start);
    std::string part = path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    int index = -1;
    if (const size_t b = part.find('['); b != std::string::npos) {
      index = std::stoi(part.substr(b + 1));
      part = part.substr(0, b);
    }
    const auto* f = m->GetDescriptor()->FindFieldByName(part);
    const auto* r = m->GetReflection();
    if (dot == std::string::npos) {
      const bool big = v > 1.0, small = v < -1.0;
      switch (f->cpp_type()) {
        case FieldDescriptor::CPPTYPE_DOUBLE:
          r->SetDouble(m, f, v);
          break;
        case FieldDescriptor::CPPTYPE_FLOAT:
          r->SetFloat(m, f, static_cast<float>(v));
          break;
        case FieldDescriptor::CPPTYPE_INT32:
          r->SetInt32(m, f, big ? INT32_MAX : small ? INT32_MIN : static_cast<std::int32_t>(std::isfinite(v) ? v : 0));
          break;
        case FieldDescriptor::CPPTYPE_INT64:
          r->SetInt64(m, f, big ? INT64_MAX : small ? INT64_MIN : static_cast<std::int64_t>(std::isfinite(v) ? v : 0));
          break;
        case FieldDescriptor::CPPTYPE_UINT32:
          r->SetUInt32(m, f, big ? UINT32_MAX : 0);
          break;
        case FieldDescriptor::CPPTYPE_UINT64:
          r->SetUInt64(m, f, big ? UINT64_MAX : 0);
          break;
        default:
          break;
      }
      return;
    }
    m = index >= 0 ? r->MutableRepeatedMessage(m, f, index) : r->MutableMessage(m, f);
    start = dot + 1;
  }
}
}  // namespace

TEST_F(ControlServiceTest, EveryNumericFieldOverExtremeValuesIsRefusedOrAnsweredFinitely) {
  v1::ControlRequest full = config();
  auto* c = full.mutable_config();
  core::MppiSettings small;
  small.rollouts = 32;
  small.horizon_steps = 10;
  wire::toProto(small, c->mutable_settings());                              // every setting present
  wire::toProto(*core::findDronePreset("thesis-sim"), c->mutable_model());  // the model's fields, not the preset
  wire::toProto(core::Vec3{2.0f, 1.0f, 2.5f}, c->add_waypoints_m());
  wire::addObstacle(core::Obstacle::cylinder(5.0f, 5.0f, 0.3f, 0.0f, 3.0f), c);
  wire::addObstacle(core::Obstacle::sphere({5.0f, -5.0f, 2.0f}, 0.3f), c);
  wire::addObstacle(core::Obstacle::box({-6.0f, -6.0f, 0.0f}, {-5.0f, -5.0f, 1.0f}), c);
  v1::ControlRequest moving = state();
  moving.mutable_state()->mutable_velocity_m_s()->set_x(1.0);
  moving.mutable_state()->mutable_body_rate_rad_s()->set_z(0.1);
  moving.mutable_state()->set_stamp_ns(10000000);
  ASSERT_TRUE(exchange({full, moving}).ok());  // the unmodified pair flies

  std::vector<std::string> config_fields, state_fields;
  collectNumericFields(full, "", &config_fields);
  collectNumericFields(moving, "", &state_fields);
  ASSERT_GT(config_fields.size(), 50u);
  ASSERT_GT(state_fields.size(), 10u);
  const double values[] = {1e300, -1e300, 1e-300, 4.9e-324, std::nan(""), INFINITY, -INFINITY, -0.0};
  auto finiteCommand = [](const v1::Command& cmd) {
    return std::isfinite(cmd.collective_thrust_n()) && std::isfinite(cmd.body_rate_rad_s().x()) &&
           std::isfinite(cmd.body_rate_rad_s().y()) && std::isfinite(cmd.body_rate_rad_s().z()) &&
           std::isfinite(cmd.throttle());
  };
  int refused = 0, answered = 0;
  auto check = [&](const std::vector<v1::ControlRequest>& messages, const std::string& what) {
    std::vector<v1::Command> commands;
    const grpc::Status st = exchange(messages, nullptr, &commands);
    EXPECT_TRUE(st.ok() || st.error_code() == grpc::StatusCode::INVALID_ARGUMENT ||
                st.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED)
        << what << ": " << st.error_code() << " " << st.error_message();
    (st.ok() ? answered : refused)++;
    for (const auto& cmd : commands) EXPECT_TRUE(finiteCommand(cmd)) << what;
  };
  for (const auto& field : config_fields)
    for (double v : values) {
      v1::ControlRequest bad = full;
      setNumericField(&bad, field, v);
      check({bad, moving, moving}, field + " = " + std::to_string(v));
    }
  for (const auto& field : state_fields)
    for (double v : values) {
      v1::ControlRequest bad = moving;
      setNumericField(&bad, field, v);
      check({full, moving, bad, moving}, field + " = " + std::to_string(v));
    }
  std::printf("swept %zu config and %zu state fields x %zu values: %d sessions refused, %d answered\n",
              config_fields.size(), state_fields.size(), std::size(values), refused, answered);
  EXPECT_GT(refused, 0);
  EXPECT_GT(answered, 0);
}

// Primitive guidance end to end on the CPU: the shipped database through the live index, a
// 5-waypoint generated track, every waypoint passed, most commands on a primitive, queries timed.
TEST_F(ControlServiceTest, FliesATrackGuidedByTheShippedPrimitives) {
  db::LivePrimitiveIndex index(std::string(MPPI_SOURCE_DIR) + "/data/primitives.db");
  service::LivePrimitiveSource source(index, &metrics_);
  service_->setPrimitiveSource(&source);
  core::TrackGeneratorParams gen;
  gen.waypoints = 5;
  sim::FlightOptions options;
  options.settings.reference = core::ReferenceKind::kPrimitive;
  options.overrides = {"reference"};
  sim::FlightResult result;
  std::string error;
  ASSERT_TRUE(sim::flyTrack(channel_, core::generateTrack(gen, 11), options, 1, &result, &error)) << error;
  EXPECT_TRUE(result.success) << result.waypoints_passed << "/" << result.waypoints_total;
  EXPECT_GT(result.primitive_steps, 0);
  EXPECT_GE(harness_.metricSum("mppi_primitive_query_duration_seconds"), 3.0);  // one per triplet at least
  EXPECT_EQ(result.failsafe_steps, 0);
  service_->setPrimitiveSource(nullptr);
}

// Eq. 5.1 end to end on the CPU (thesis Fig. 5.8 and 5.9): the shipped obstacle tracks, with a
// cylinder, sphere and box each across the straight line between waypoints. With the collision
// cost the drone passes every waypoint without touching one; without it the simulator counts
// the drone flying through them, so the collision count measures something.
TEST_F(ControlServiceTest, ObstaclesOfEveryShapeAreAvoidedAndCollisionsCounted) {
  for (const char* name : {"obstacles-slalom", "obstacles-pillar"}) {
    const core::Track track = core::loadTrack(std::string(MPPI_SOURCE_DIR) + "/data/tracks/" + name + ".json");
    ASSERT_FALSE(track.obstacles.empty());
    sim::FlightResult avoided, ignored;
    std::string error;
    ASSERT_TRUE(sim::flyTrack(channel_, track, sim::FlightOptions{}, 1, &avoided, &error)) << error;
    EXPECT_EQ(avoided.collisions, 0) << name;
    EXPECT_TRUE(avoided.success) << name << ": " << avoided.waypoints_passed << "/" << avoided.waypoints_total;
    sim::FlightOptions blind;
    blind.settings.costs.obstacle.collision_cost = 0.0f;
    blind.overrides = {"collision_cost"};
    ASSERT_TRUE(sim::flyTrack(channel_, track, blind, 1, &ignored, &error)) << error;
    EXPECT_GT(ignored.collisions, 0) << name;
    EXPECT_FALSE(ignored.success) << name;
  }
}

TEST_F(ControlServiceTest, APrimitiveSessionWithoutPrimitivesFliesTheFallbackAndSaysSo) {
  auto c = config();
  c.mutable_config()->mutable_settings()->set_reference(v1::REFERENCE_KIND_PRIMITIVE);
  auto stub = v1::ControlService::NewStub(channel_);
  grpc::ClientContext ctx;
  auto stream = stub->Control(&ctx);
  ASSERT_TRUE(stream->Write(c));
  v1::ControlResponse r;
  ASSERT_TRUE(stream->Read(&r));
  ASSERT_TRUE(r.has_accepted());
  EXPECT_EQ(r.accepted().primitives_available(), 0u);
  EXPECT_NE(r.accepted().note().find("linear fallback"), std::string::npos) << r.accepted().note();
  EXPECT_EQ(r.accepted().settings().reference(), v1::REFERENCE_KIND_PRIMITIVE);
  ASSERT_TRUE(stream->Write(state()));
  ASSERT_TRUE(stream->Read(&r));
  ASSERT_TRUE(r.has_command());
  EXPECT_EQ(r.command().tracking(), v1::TRACKED_REFERENCE_FALLBACK_LINEAR);
  stream->WritesDone();
  while (stream->Read(&r)) {
  }
  EXPECT_TRUE(stream->Finish().ok());
}

// Issue 12, finding 8: bytes that are no ControlRequest (cut short, or garbage) end the stream
// with INVALID_ARGUMENT, counted as a rejection, instead of OK as if the client had closed.
TEST_F(ControlServiceTest, TruncatedOrGarbageRequestBytesAreInvalidArgument) {
  std::string valid;
  ASSERT_TRUE(config().SerializeToString(&valid));
  for (const std::string& bytes : {valid.substr(0, valid.size() / 2), std::string("\xff\xff\xff\xff garbage")}) {
    grpc::GenericStub stub(channel_);
    grpc::CompletionQueue cq;
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
    auto call = stub.PrepareCall(&ctx, "/mppi.v1.ControlService/Control", &cq);
    auto await = [&cq](std::intptr_t expected) {
      void* tag = nullptr;
      bool ok = false;
      ASSERT_TRUE(cq.Next(&tag, &ok));
      EXPECT_EQ(reinterpret_cast<std::intptr_t>(tag), expected);
    };
    call->StartCall(reinterpret_cast<void*>(1));
    await(1);
    grpc::Slice slice(bytes);
    call->Write(grpc::ByteBuffer(&slice, 1), reinterpret_cast<void*>(2));
    await(2);
    grpc::Status status;
    call->Finish(&status, reinterpret_cast<void*>(3));
    await(3);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << status.error_message();
    EXPECT_NE(status.error_message().find("not a valid mppi.v1.ControlRequest"), std::string::npos);
    cq.Shutdown();
    void* tag = nullptr;
    bool ok = false;
    while (cq.Next(&tag, &ok)) {
    }
  }
}

TEST_F(ControlServiceTest, EmptyRequestIsInvalid) {
  expectStatus(exchange({v1::ControlRequest{}}), grpc::StatusCode::INVALID_ARGUMENT, "request");
}

TEST_F(ControlServiceTest, MetricsCountCommandsAndRejections) {
  exchange({config(), state(), state()});
  exchange({state()});
  auto collect = [&] {
    std::map<std::string, double> sums;
    for (const auto& family : metrics_.registry()->Collect())
      for (const auto& m : family.metric)
        sums[family.name] += m.counter.value + m.gauge.value + static_cast<double>(m.histogram.sample_count);
    return sums;
  };
  // The server ends a session (and lowers the gauge) in OnDone, which may run just after the
  // client has seen the stream's status: wait for it rather than race it.
  std::map<std::string, double> totals = collect();
  for (int i = 0; i < 1000 && totals["mppi_active_sessions"] != 0.0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    totals = collect();
  }
  EXPECT_EQ(totals["mppi_commands_total"], 2.0);
  EXPECT_EQ(totals["mppi_rejected_requests_total"], 1.0);
  EXPECT_EQ(totals["mppi_solve_duration_seconds"], 2.0);
  EXPECT_EQ(totals["mppi_active_sessions"], 0.0);
  EXPECT_EQ(totals["mppi_build_info"], 1.0);
}

}  // namespace
}  // namespace mppi

namespace mppi {
namespace {

// client::FailoverSession resumes only sessions whose server went away: a state the server
// refuses ends the session with the server's own status, and nothing is reopened.
TEST_F(ControlServiceTest, AFailoverSessionEndsWithTheServersStatusWhenTheServerEndsIt) {
  v1::SessionAccepted accepted;
  grpc::Status status;
  auto session = client::FailoverSession::open(channel_, hoverConfig().config(), &accepted, &status);
  ASSERT_NE(session, nullptr) << status.error_message();
  ASSERT_TRUE(session->send(hoverState().state()));
  const auto first = session->receive(std::chrono::seconds(30));
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->waypoints_passed(), 0u);  // no failover, no offset
  auto bad = hoverState().state();
  bad.set_sequence(2);
  bad.mutable_orientation()->set_x(0.5);
  session->send(bad);
  EXPECT_FALSE(session->receive(std::chrono::seconds(30)).has_value());
  EXPECT_TRUE(session->ended());
  EXPECT_EQ(session->failovers(), 0);
  const grpc::Status end = session->close();
  EXPECT_EQ(end.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << end.error_message();
  EXPECT_NE(end.error_message().find("state.orientation"), std::string::npos) << end.error_message();
  EXPECT_FALSE(session->send(hoverState().state()));  // ended for good
}

}  // namespace
}  // namespace mppi

namespace mppi {
namespace {

using test::HandFlight;
using test::waypointUpdate;

// A mission planner replaces the waypoints still to fly, then appends one: the session keeps
// its count of passed waypoints and flies the new ones to the end.
TEST_F(ControlServiceTest, AnUpdateReplacesAndAppendsWaypointsMidFlight) {
  HandFlight flight(channel_, {{2, 0, 5}, {30, 30, 5}}, {0, 0, 5});
  v1::Command c = flight.fly(200);
  ASSERT_EQ(c.waypoints_passed(), 1u) << "the first waypoint, 2 m away, is passed within 2 s";
  const auto replaced = flight.stream().update(waypointUpdate(v1::SessionUpdate::WAYPOINT_CHANGE_REPLACE, {{2, 3, 5}}),
                                               std::chrono::seconds(30));
  ASSERT_TRUE(replaced.has_value());
  ASSERT_EQ(replaced->waypoints_m_size(), 2);  // the passed one, then the new one
  EXPECT_EQ(replaced->waypoints_m(1).y(), 3.0);
  EXPECT_EQ(replaced->waypoints_passed(), 1u);
  const auto appended = flight.stream().update(waypointUpdate(v1::SessionUpdate::WAYPOINT_CHANGE_APPEND, {{0, 3, 6}}),
                                               std::chrono::seconds(30));
  ASSERT_TRUE(appended.has_value());
  ASSERT_EQ(appended->waypoints_m_size(), 3);
  c = flight.fly(1500);
  EXPECT_EQ(c.status(), v1::COMMAND_STATUS_TRACK_COMPLETE);
  EXPECT_EQ(c.waypoints_passed(), 3u);
  EXPECT_LT(core::norm(flight.sim().state().position - core::Vec3{0, 3, 6}), 1.0f);  // not at the dropped (30, 30)
  EXPECT_TRUE(flight.stream().close().ok());
}

// New obstacles and a new pace are acknowledged and flown; the next command comes at once.
TEST_F(ControlServiceTest, AnUpdateReplacesObstaclesAndThePace) {
  HandFlight flight(channel_, {{6, 0, 5}}, {0, 0, 5});
  flight.fly(20);
  v1::SessionUpdate u;
  u.set_replace_obstacles(true);
  auto* s = u.add_sphere_obstacles();
  s->mutable_center_m()->set_x(3.0);
  s->mutable_center_m()->set_z(5.0);
  s->set_radius_m(0.5);
  u.set_reference_speed_m_s(3.0);
  const auto ack = flight.stream().update(u, std::chrono::seconds(30));
  ASSERT_TRUE(ack.has_value());
  EXPECT_EQ(ack->obstacles(), 1u);
  EXPECT_DOUBLE_EQ(ack->settings().reference_speed_m_s(), 3.0);
  bool entered = false;
  for (int i = 0; i < 800 && !entered; ++i) {
    const v1::Command c = flight.fly(1);
    entered = core::norm(flight.sim().state().position - core::Vec3{3, 0, 5}) < 0.5f;
    if (c.status() == v1::COMMAND_STATUS_TRACK_COMPLETE) break;
  }
  EXPECT_FALSE(entered) << "the drone flew through the sphere the update added";
  v1::SessionUpdate clear;
  clear.set_replace_obstacles(true);  // and none: clears them
  const auto cleared = flight.stream().update(clear, std::chrono::seconds(30));
  ASSERT_TRUE(cleared.has_value());
  EXPECT_EQ(cleared->obstacles(), 0u);
  EXPECT_TRUE(flight.stream().close().ok());
}

TEST_F(ControlServiceTest, BadUpdatesAreInvalidNamingTheField) {
  auto update = [](auto edit) {
    v1::ControlRequest r;
    edit(r.mutable_update());
    return r;
  };
  expectStatus(exchange({update([](v1::SessionUpdate*) {})}), grpc::StatusCode::FAILED_PRECONDITION, "update");
  expectStatus(exchange({config(), update([](v1::SessionUpdate* u) {
                           wire::toProto(core::Vec3{1, 1, 1}, u->add_waypoints_m());
                         })}),
               grpc::StatusCode::INVALID_ARGUMENT, "waypoint_change KEEP");
  expectStatus(exchange({config(), update([](v1::SessionUpdate* u) {
                           u->set_waypoint_change(v1::SessionUpdate::WAYPOINT_CHANGE_REPLACE);
                         })}),
               grpc::StatusCode::INVALID_ARGUMENT, "update.waypoints_m must not be empty");
  expectStatus(exchange({config(), update([](v1::SessionUpdate* u) {
                           u->set_waypoint_change(v1::SessionUpdate::WAYPOINT_CHANGE_APPEND);
                           u->add_waypoints_m()->set_x(std::numeric_limits<double>::quiet_NaN());
                         })}),
               grpc::StatusCode::INVALID_ARGUMENT, "update.waypoints_m[0]");
  expectStatus(exchange({config(), update([](v1::SessionUpdate* u) { u->add_obstacles()->set_radius_m(1.0); })}),
               grpc::StatusCode::INVALID_ARGUMENT, "without replace_obstacles");
  expectStatus(exchange({config(), update([](v1::SessionUpdate* u) {
                           u->set_replace_obstacles(true);
                           u->add_obstacles()->set_radius_m(-1.0);
                         })}),
               grpc::StatusCode::INVALID_ARGUMENT, "update.obstacles[0].radius_m");
  expectStatus(exchange({config(), update([](v1::SessionUpdate* u) { u->set_reference_speed_m_s(-4.0); })}),
               grpc::StatusCode::INVALID_ARGUMENT, "reference_speed");
  // New obstacles are admitted as a config's would be: at K 4096, N 20, 60 of them (work 5 M) got
  // around the 4.2 M cap; at K 64, 1024 (1.3 M) would cross into the bulk class of the config.
  auto obstacles = [](int n) {
    return [n](v1::SessionUpdate* u) {
      u->set_replace_obstacles(true);
      for (int i = 0; i < n; ++i) {
        auto* o = u->add_obstacles();
        o->set_center_x_m(50.0);
        o->set_center_y_m(50.0);
        o->set_radius_m(1.0);
      }
    };
  };
  v1::ControlRequest wide = config();
  wide.mutable_config()->mutable_settings()->set_rollouts(4096);
  expectStatus(exchange({wide, update(obstacles(60))}), grpc::StatusCode::RESOURCE_EXHAUSTED,
               "update.obstacles: max_work_per_session");
  expectStatus(exchange({config(), update(obstacles(1024))}), grpc::StatusCode::RESOURCE_EXHAUSTED,
               "background priority");
}

}  // namespace
}  // namespace mppi
