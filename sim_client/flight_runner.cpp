#include "sim_client/flight_runner.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <thread>

#include "client/failover_session.hpp"
#include "client/failsafe.hpp"
#include "client/flight_meta.hpp"
#include "core/waypoint_progress.hpp"
#include "proto/wire/wire.hpp"
#include "sim_client/disturbances.hpp"
#include "sim_client/interrupt.hpp"

namespace mppi::sim {
namespace {

using Clock = std::chrono::steady_clock;

double pathLength(const core::Track& t) {
  double len = 0.0;
  core::Vec3 last = t.start;
  for (const auto& w : t.waypoints) {
    len += core::norm(w - last);
    last = w;
  }
  return len;
}

}  // namespace

std::string crashOf(const core::State& x, const core::TrackBounds& b) {
  if (!std::isfinite(x.position.x + x.position.y + x.position.z + x.velocity.x + x.velocity.y + x.velocity.z))
    return "non-finite";
  if (x.position.z <= b.ground_z) return "ground";
  const core::Vec3 p = x.position;
  if (p.x < b.box_min.x || p.y < b.box_min.y || p.z < b.box_min.z || p.x > b.box_max.x || p.y > b.box_max.y ||
      p.z > b.box_max.z)
    return "box";
  return {};
}

bool insideObstacle(const std::vector<core::Obstacle>& obstacles, core::Vec3 p) {
  // Eq. 5.1's indicator itself, with no clearance: the controller's test on the exact shapes.
  const core::ObstacleCostParams exact{1.0f, 0.0f};
  return core::obstacleCost(exact, obstacles.data(), static_cast<int>(obstacles.size()), p) > 0.0f;
}

bool flyTrack(const std::shared_ptr<grpc::Channel>& channel, const core::Track& track, const FlightOptions& options,
              std::uint64_t seed, FlightResult* result, std::string* error) {
  client::SessionRequest request;
  request.preset = options.preset;
  request.model = options.model;
  request.backend = options.backend;
  request.client_name = options.client_name;
  request.settings = options.settings;
  request.settings.seed = seed;
  request.overrides = options.overrides;
  request.overrides.push_back("seed");
  request.waypoints = track.waypoints;
  request.obstacles = track.obstacles;
  const v1::SessionConfig config = client::sessionConfig(request);

  v1::SessionAccepted accepted;
  grpc::Status status;
  client::FailoverSession::Options failover;
  failover.resume_within = options.resume_within;
  auto stream = client::FailoverSession::open(channel, config, &accepted, &status, failover);
  if (!stream) {
    // UNAVAILABLE: no server answered at all, which is not the server rejecting the session.
    *error = std::string(status.error_code() == grpc::StatusCode::UNAVAILABLE ? "no session: " : "session rejected: ") +
             status.error_message() + " (code " + std::to_string(status.error_code()) + ")";
    return false;
  }
  const core::DroneParameters params = wire::fromProto(accepted.model());
  const core::DroneModel model = core::makeDroneModel(params);
  const float radius = static_cast<float>(accepted.settings().waypoint_radius_m());
  const double speed = accepted.settings().reference_speed_m_s();
  const double max_time = options.max_time_s > 0.0 ? options.max_time_s : 2.0 * pathLength(track) / speed + 10.0;
  // The simulator steps at the session's control period, as the server resolved it.
  const float dt = static_cast<float>(accepted.settings().control_period_s());

  core::State initial;
  initial.position = track.start;
  const std::unique_ptr<Plant> plant = makePlant(options.plant, model, initial, seed);
  Plant& sim = *plant;
  EstimationNoise estimate(options.plant.estimation_noise, seed);
  CommandDelay link(options.plant.latency_s, options.plant.latency_jitter_s, seed);
  link.send(0.0, client::failsafeHover(model, initial), /*immediate=*/true);  // until a command arrives
  core::WaypointProgress progress(track.waypoints, radius);
  FlightRecorder recorder;
  TumbleWatch tumble(options.max_tilt_deg, options.max_tilt_s);
  recorder.addSample(sim.state().position, sim.state().velocity, 0.0);

  std::ofstream csv;
  if (!options.csv_path.empty()) {
    csv.open(options.csv_path);
    if (!csv) {
      *error = "cannot write " + options.csv_path;
      stream->close();
      return false;
    }
    csv.precision(9);  // floats round-trip exactly, so mppi-replay can reproduce the commands
    client::FlightMeta meta;
    meta.track = track;
    meta.drone = params;
    meta.preset = options.model ? "" : options.preset;  // a model sent whole is no preset
    meta.seed = seed;
    meta.session_settings = accepted.settings();
    try {
      client::writeFlightMeta(meta, client::metaPathFor(options.csv_path));
    } catch (const std::exception& e) {
      *error = e.what();
      stream->close();
      return false;
    }
    csv << "t_s,sequence,px,py,pz,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz,thrust_cmd_n,wx_cmd,wy_cmd,wz_cmd,"
           "rotor1_n,rotor2_n,rotor3_n,rotor4_n,round_trip_us,solve_us,failsafe,next_waypoint,tracking,primitive_id,"
           "ref_x,ref_y,ref_z\n";
  }

  *result = FlightResult{};
  result->server_note = accepted.note();
  result->track = track.name;
  result->seed = seed;
  result->waypoints_total = static_cast<int>(track.waypoints.size());
  const long max_steps = static_cast<long>(std::ceil(max_time / dt));
  const auto wall_start = Clock::now();
  double t = 0.0;
  bool finished = false;
  bool was_inside = false;
  std::int64_t last_primitive = 0;
  for (long step = 0; step < max_steps && !finished && !stopRequested(); ++step) {
    v1::DroneState msg = wire::stateMessage(estimate.apply(sim.state()), static_cast<std::uint64_t>(step),
                                            static_cast<std::int64_t>(std::llround(t * 1e9)));
    if (link.lastLinkLatency() >= 0.0) msg.set_command_latency_s(link.lastLinkLatency());
    const auto sent = Clock::now();
    if (!stream->send(msg)) break;
    std::optional<v1::Command> cmd;
    const auto wait = options.realtime ? options.command_timeout : options.lockstep_timeout;
    for (;;) {  // discard answers to older states that arrived late
      const auto left = wait - std::chrono::duration_cast<std::chrono::microseconds>(Clock::now() - sent);
      if (left.count() <= 0) break;
      cmd = stream->receive(left);
      if (!cmd || cmd->sequence() == static_cast<std::uint64_t>(step)) break;
      cmd.reset();
    }
    const double rtt = std::chrono::duration<double>(Clock::now() - sent).count();
    core::Control u;
    // In lockstep the simulated drone waited for the command, so it is as fresh as it was sent.
    bool failsafe = !cmd || (options.realtime && rtt > cmd->valid_for_s());
    if (!failsafe) {
      u = wire::commandControl(*cmd);
      if (cmd->tracking() == v1::TRACKED_REFERENCE_PRIMITIVE) {
        ++result->primitive_steps;
        if (cmd->primitive_id() != last_primitive) result->query_step_solve_s.push_back(cmd->solve_duration_s());
        last_primitive = cmd->primitive_id();
      }
      if (cmd->tracking() == v1::TRACKED_REFERENCE_FALLBACK_LINEAR) ++result->fallback_steps;
      result->round_trip_s.push_back(rtt);
      recorder.addReferenceDistance(core::norm(sim.state().position - wire::fromProto(cmd->reference_position_m())));
      result->solve_s.push_back(cmd->solve_duration_s());
      result->beyond_solve_s.push_back(rtt - cmd->solve_duration_s());
    } else {
      u = client::failsafeHover(model, sim.state());
      ++result->failsafe_steps;
      if (stream->ended()) break;
    }
    const core::State sent_state = sim.state();  // the row logs the state this command answered
    // Where the reference was at this state's time (d_ref); the state itself without a command.
    const core::Vec3 reference = cmd ? wire::fromProto(cmd->reference_position_m()) : sent_state.position;
    const double t_sent = t;
    // The command reaches the drone after the link's latency (the failsafe is on board: at once);
    // the plant flies each command from its arrival, so a period may hold two.
    link.send(t, u, failsafe);
    double flown = t;
    const double end = t + dt;
    while (flown < end - 1e-9) {
      const core::Control& now = link.flownAt(flown);
      const double until = std::min(end, link.nextChange(flown));
      sim.step(now, static_cast<float>(until - flown));
      flown = until;
    }
    t += dt;
    recorder.addSample(sim.state().position, sim.state().velocity, dt);
    if (options.record_path) result->path.push_back({t, sim.state().position, cmd ? cmd->primitive_id() : 0});
    progress.update(sim.state().position);
    if (csv.is_open()) {
      const auto& x = sent_state;
      const float* rotor = sim.rotorThrusts();
      // The time in full (17 digits): mppi-replay sends the same stamp, which paces the reference,
      // so the replayed commands match to the last bit (with lambda 10 every rollout weighs in).
      csv << std::setprecision(17) << t_sent << std::setprecision(9) << ',' << step << ',' << x.position.x << ','
          << x.position.y << ',' << x.position.z << ',' << x.orientation.w << ',' << x.orientation.x << ','
          << x.orientation.y << ',' << x.orientation.z << ',' << x.velocity.x << ',' << x.velocity.y << ','
          << x.velocity.z << ',' << x.body_rate.x << ',' << x.body_rate.y << ',' << x.body_rate.z << ',' << u.thrust
          << ',' << u.body_rate.x << ',' << u.body_rate.y << ',' << u.body_rate.z << ',' << rotor[0] << ',' << rotor[1]
          << ',' << rotor[2] << ',' << rotor[3] << ',' << (failsafe ? 0.0 : rtt * 1e6) << ','
          << (cmd ? cmd->solve_duration_s() * 1e6 : 0.0) << ',' << (failsafe ? 1 : 0) << ',' << progress.next() << ','
          << (cmd ? v1::TrackedReference_Name(cmd->tracking()) : std::string("none")) << ','
          << (cmd ? cmd->primitive_id() : 0) << ',' << reference.x << ',' << reference.y << ',' << reference.z << '\n';
    }
    const bool inside = insideObstacle(track.obstacles, sim.state().position);
    if (inside && !was_inside) ++result->collisions;  // entries, not steps inside
    was_inside = inside;
    result->crash = crashOf(sim.state(), track.bounds);
    if (result->crash.empty() && tumble.update(sim.state(), dt)) result->crash = "tilt";
    if (progress.complete() || !result->crash.empty()) finished = true;
    if (options.realtime) std::this_thread::sleep_until(wall_start + std::chrono::duration<double>(t));
  }
  result->waypoints_passed = progress.passed();
  result->success = progress.passed() == result->waypoints_total && result->crash.empty() && result->collisions == 0;
  result->time_s = t;
  result->failovers = stream->failovers();
  result->longest_resume_s = stream->longestResumeS();
  recorder.finish(result);
  const grpc::Status end = stream->close();
  if (stopRequested() && !finished) {
    char at[32];
    std::snprintf(at, sizeof at, "%.2f", t);
    *error = std::string("interrupted at ") + at + " s" +
             (options.csv_path.empty() ? "" : " (" + options.csv_path + " ends on the last whole step)");
    return false;
  }
  if (!end.ok() && end.error_code() != grpc::StatusCode::CANCELLED) {
    *error = "session ended with " + end.error_message();
    return false;
  }
  return true;
}

}  // namespace mppi::sim
