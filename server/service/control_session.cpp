#include "server/service/control_session.hpp"

#include <cstdio>
#include <utility>

#include "proto/wire/wire.hpp"
#include "server/service/log.hpp"

namespace mppi::service {
namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// The reference a session tracks: primitives when asked for and the server has a database,
/// else the linear reference; `note` says why a primitive session flies the fallback (reported
/// in SessionAccepted and the start log line, never an error mid-flight).
struct ReferenceChoice {
  ReferenceFactory factory;
  std::string note;
  std::size_t primitives = 0;  ///< stored for the session's drone model
};

ReferenceChoice chooseReference(const core::MppiSettings& settings, const std::string& model,
                                const PrimitiveSource* source) {
  ReferenceChoice c;
  if (settings.reference != core::ReferenceKind::kPrimitive) {
    c.factory = linearReference();
    return c;
  }
  if (source == nullptr) {
    c.factory = linearFallbackReference();
    c.note = "reference primitive: this server has no primitive database (--primitive-db); flying the linear fallback";
    return c;
  }
  c.factory = primitiveReference(*source, model);
  c.primitives = source->primitiveCount(model);
  if (c.primitives == 0)
    c.note = "reference primitive: no primitives for drone model '" + logValue(model) +
             "' in the server's database; flying the linear fallback (or a prepared mission's course flight)";
  return c;
}

}  // namespace

ControlSession::ControlSession(ControlService& service, grpc::CallbackServerContext* context)
    : service_(service), context_(context), id_(service.nextSessionId()), peer_(service.peerName(context->peer())) {
  const grpc::Status st = service_.admission().open(
      peer_, context_, [this] { return closeIdle(); }, &admission_id_);
  if (!st.ok()) {
    reject(st);
    return;
  }
  startRead();
}

void ControlSession::startRead() {
  std::lock_guard<std::mutex> lock(finish_mutex_);
  if (finished_) return;
  reading_ = true;
  StartRead(&in_);
}

Admission::IdleReply ControlSession::closeIdle() {
  std::lock_guard<std::mutex> lock(finish_mutex_);
  if (solving_) return Admission::IdleReply::kBusy;
  if (finished_ || !reading_) return Admission::IdleReply::kCannot;
  finished_ = true;
  char timeout[32];
  std::snprintf(timeout, sizeof timeout, "%g", service_.options().admission.idle_timeout_s);
  Finish({grpc::StatusCode::DEADLINE_EXCEEDED, std::string("idle: no message for ") + timeout +
                                                   " s (the server's --idle-timeout-s); the session is closed"});
  return Admission::IdleReply::kClosed;
}

void ControlSession::OnReadDone(bool ok) {
  {
    std::lock_guard<std::mutex> lock(finish_mutex_);
    reading_ = false;
    if (finished_) return;  // closed while idle: this read ends with ok = false, OnDone follows
  }
  if (!ok) {  // the client closed its side: a normal end of session
    finish(grpc::Status::OK);
    return;
  }
  request_.Clear();
  if (!grpc::SerializationTraits<v1::ControlRequest>::Deserialize(&in_, &request_).ok()) {
    reject({grpc::StatusCode::INVALID_ARGUMENT,
            "request: not a valid mppi.v1.ControlRequest (truncated or garbage bytes)"});
    return;
  }
  switch (request_.request_case()) {
    case v1::ControlRequest::kConfig:
      service_.admission().touch(admission_id_);
      handleConfig(request_.config());
      break;
    case v1::ControlRequest::kState:
      service_.admission().touch(admission_id_);
      handleState(request_.state());
      break;
    case v1::ControlRequest::kUpdate:
      service_.admission().touch(admission_id_);
      handleUpdate(request_.update());
      break;
    default:
      reject({grpc::StatusCode::INVALID_ARGUMENT, "request: set config, state or update"});
  }
}

void ControlSession::handleConfig(const v1::SessionConfig& config) {
  if (controller_) {
    reject({grpc::StatusCode::FAILED_PRECONDITION, "config: the session is already configured"});
    return;
  }
  ParsedSession parsed;
  grpc::Status st = parseSessionConfig(config, service_.options().defaults, service_.options().limits, &parsed);
  if (!st.ok()) {
    reject(st);
    return;
  }
  backend_name_ = service_.backends().resolve(parsed.backend);
  if (backend_name_.empty()) {
    reject({grpc::StatusCode::INVALID_ARGUMENT, "config.backend: '" + logValue(parsed.backend, 32) +
                                                    "' is not available on this server (GetCapabilities lists them)"});
    return;
  }
  const double work = sessionWork(parsed.settings.rollouts, parsed.settings.horizon_steps,
                                  static_cast<int>(parsed.task.obstacles.size()));
  st = service_.admission().admitWork(admission_id_, work);
  if (!st.ok()) {
    reject(st);
    return;
  }
  drone_ = parsed.drone;
  started_ = std::chrono::steady_clock::now();
  bulk_ = work > service_.options().admission.bulk_work;
  const SessionShape shape = sessionShape(parsed.settings, parsed.task);
  ReferenceChoice reference = chooseReference(parsed.settings, drone_.name, service_.primitiveSource());
  const std::string& note = reference.note;
  const std::size_t primitives = reference.primitives;
  int gpu = -1;
  controller_ = std::make_unique<WaypointController>(
      core::makeDroneModel(parsed.drone), parsed.settings, std::move(parsed.task),
      service_.backends().create(backend_name_, shape, bulk_, &gpu), std::move(reference.factory));
  service_.metrics().sessionStarted();
  logLine("session " + id_ + " start peer=" + logValue(peer_) + " client=\"" + logValue(config.client_name()) +
          "\" drone=\"" + logValue(drone_.name) + "\"" + " backend=" + backend_name_ +
          (gpu >= 0 && service_.backends().gpuCount() > 1 ? " gpu=" + std::to_string(gpu) : "") +
          " K=" + std::to_string(parsed.settings.rollouts) + " N=" + std::to_string(parsed.settings.horizon_steps) +
          " waypoints=" + std::to_string(config.waypoints_m_size()) + (bulk_ ? " bulk" : "") +
          " reference=" + core::formatSetting(parsed.settings, core::settingSpec("reference")) +
          (note.empty() ? "" : " (" + note + ")"));
  response_.Clear();
  auto* accepted = response_.mutable_accepted();
  accepted->set_session_id(id_);
  accepted->set_backend(backend_name_);
  wire::toProto(drone_, accepted->mutable_model());
  accepted->set_primitives_available(static_cast<std::uint32_t>(primitives));
  accepted->set_note(note);
  wire::toProto(controller_->optimizer().settings(), accepted->mutable_settings());
  writing_command_ = false;
  write();
}

// Between two states: the session reads one message at a time and a solve runs only between a
// state's read and its command's write, so the controller is never changed under a solve.
void ControlSession::handleUpdate(const v1::SessionUpdate& update) {
  if (!controller_) {
    reject({grpc::StatusCode::FAILED_PRECONDITION, "update: the first message of a session must be a config"});
    return;
  }
  ParsedUpdate parsed;
  const grpc::Status st = parseSessionUpdate(update, controller_->task(), controller_->waypointsPassed(),
                                             controller_->optimizer().settings(), service_.options().limits, &parsed);
  if (!st.ok()) {
    reject(st);
    return;
  }
  if (parsed.obstacles) {
    // New obstacles change the session's work (K N (1 + obstacles)): admitted again, as at the
    // config, or an update got around the quotas (1024 obstacles: 10.5 M of work against a
    // 4.2 M cap). The priority class is the config's, so an update may not cross into bulk.
    const core::MppiSettings& settings = controller_->optimizer().settings();
    const double work =
        sessionWork(settings.rollouts, settings.horizon_steps, static_cast<int>(parsed.obstacles->size()));
    if (const grpc::Status admitted = service_.admission().admitWork(admission_id_, work); !admitted.ok()) {
      reject({admitted.error_code(), "update.obstacles: " + admitted.error_message()});
      return;
    }
    if (!bulk_ && work > service_.options().admission.bulk_work) {
      char message[256];
      std::snprintf(message, sizeof message,
                    "update.obstacles: the session's work would be %g, over %g, where sessions solve at background "
                    "priority; the class is set at the config (open a session with these obstacles)",
                    work, service_.options().admission.bulk_work);
      reject({grpc::StatusCode::RESOURCE_EXHAUSTED, message});
      return;
    }
  }
  controller_->changeTask(std::move(parsed.remaining_waypoints), std::move(parsed.obstacles),
                          parsed.reference_speed_m_s);
  const ControlTask& task = controller_->task();
  logLine("session " + id_ + " update waypoints=" + std::to_string(task.waypoints.size()) + " passed=" +
          std::to_string(controller_->waypointsPassed()) + " obstacles=" + std::to_string(task.obstacles.size()));
  response_.Clear();
  auto* updated = response_.mutable_updated();
  for (const core::Vec3& w : task.waypoints) wire::toProto(w, updated->add_waypoints_m());
  updated->set_waypoints_passed(static_cast<std::uint32_t>(controller_->waypointsPassed()));
  updated->set_obstacles(static_cast<std::uint32_t>(task.obstacles.size()));
  wire::toProto(controller_->optimizer().settings(), updated->mutable_settings());
  writing_command_ = false;
  write();
}

void ControlSession::handleState(const v1::DroneState& state) {
  if (!controller_) {
    reject({grpc::StatusCode::FAILED_PRECONDITION, "state: the first message of a session must be a config"});
    return;
  }
  core::State x;
  grpc::Status st = parseDroneState(state, service_.options().limits, &x);
  if (st.ok()) st = checkStateIntegrable(x, controller_->optimizer().settings().step_s);
  if (!st.ok()) {
    reject(st);
    return;
  }
  state_received_ = std::chrono::steady_clock::now();
  if (const double max_s = service_.options().admission.max_session_s;
      max_s > 0.0 && std::chrono::duration<double>(state_received_ - started_).count() > max_s) {
    reject({grpc::StatusCode::DEADLINE_EXCEEDED,
            "session: longer than the server's max_session_s of " + std::to_string(max_s) + " s; open a new one"});
    return;
  }
  const std::uint64_t sequence = state.sequence();
  const std::int64_t stamp_ns = state.stamp_ns();
  // Solve off gRPC's threads; the reactor stays alive because no Finish() happens meanwhile.
  const std::optional<double> latency_s =
      state.has_command_latency_s() ? std::optional<double>(state.command_latency_s()) : std::nullopt;
  solving_ = true;  // until the command is written: not idle, however long the solve takes
  (bulk_ ? service_.bulkExecutor() : service_.executor()).post([this, x, sequence, stamp_ns, latency_s] {
    solve(x, sequence, stamp_ns, latency_s);
  });
}

void ControlSession::solve(core::State state, std::uint64_t sequence, std::int64_t stamp_ns,
                           std::optional<double> latency_s) {
  const auto t0 = std::chrono::steady_clock::now();
  service_.metrics().observeExecutorQueue(std::chrono::duration<double>(t0 - state_received_).count());
  ControlStep step;
  try {
    step = controller_->update(state, static_cast<double>(stamp_ns) * 1e-9, latency_s);
  } catch (const SolveCancelled& e) {
    finish({grpc::StatusCode::UNAVAILABLE, e.what()});
    return;
  } catch (const NonFinitePlan& e) {  // never sent as a command: the session ends instead
    logLine("session " + id_ + " " + e.what());
    service_.metrics().countRejected(grpc::StatusCode::INTERNAL);
    finish({grpc::StatusCode::INTERNAL, std::string("controller failure: ") + e.what()});
    return;
  } catch (const std::exception& e) {  // a backend failure (CUDA error) ends this session only
    logLine("session " + id_ + " backend " + backend_name_ + " failed: " + e.what());
    service_.metrics().countRejected(grpc::StatusCode::INTERNAL);
    finish({grpc::StatusCode::INTERNAL, std::string("backend failure: ") + e.what()});
    return;
  }
  const double solve_s = secondsSince(t0);
  controller_->reportSolveTime(solve_s);
  const core::MppiSettings& s = controller_->optimizer().settings();

  service_.metrics().observeSolve(backend_name_, solve_s);
  if (solve_s > s.control_period_s) {  // the next state is due one control period later
    service_.metrics().countDeadlineMiss();
    ++deadline_misses_;
  }
  const char* status_name = step.track_complete ? "track_complete" : "ok";
  service_.metrics().countCommand(status_name);

  response_.Clear();
  auto* cmd = response_.mutable_command();
  cmd->set_sequence(sequence);
  cmd->set_status(step.track_complete ? v1::COMMAND_STATUS_TRACK_COMPLETE : v1::COMMAND_STATUS_OK);
  wire::setCommandControl(step.command, cmd);
  switch (step.reference.kind) {
    case ReferenceStatus::Kind::kLinear:
      cmd->set_tracking(v1::TRACKED_REFERENCE_LINEAR);
      break;
    case ReferenceStatus::Kind::kPrimitive:
      cmd->set_tracking(v1::TRACKED_REFERENCE_PRIMITIVE);
      break;
    case ReferenceStatus::Kind::kFallbackLinear:
      cmd->set_tracking(v1::TRACKED_REFERENCE_FALLBACK_LINEAR);
      break;
    case ReferenceStatus::Kind::kCourseFlight:
      cmd->set_tracking(v1::TRACKED_REFERENCE_COURSE_FLIGHT);
      break;
  }
  cmd->set_primitive_id(step.reference.primitive_id);
  wire::toProto(step.reference_position, cmd->mutable_reference_position_m());
  cmd->set_throttle(core::thrustToThrottle(drone_, step.command.thrust));
  cmd->set_solve_duration_s(solve_s);
  cmd->set_valid_for_s(core::commandValidForS(s));
  cmd->set_next_waypoint(static_cast<std::uint32_t>(step.next_waypoint));
  cmd->set_waypoints_passed(static_cast<std::uint32_t>(step.waypoints_passed));
  cmd->set_min_cost(step.stats.weights.min_cost);
  cmd->set_effective_samples(step.stats.weights.effective_samples);
  writing_command_ = true;
  ++commands_;
  write();
}

void ControlSession::OnWriteDone(bool ok) {
  if (solving_) {
    solving_ = false;
    service_.admission().touch(admission_id_);  // the idle clock runs from the command's delivery
  }
  if (!ok) {  // the client went away mid-session
    finish({grpc::StatusCode::CANCELLED, "write failed: client gone"});
    return;
  }
  if (writing_command_) {
    service_.metrics().observeCommandWrite(secondsSince(write_started_));
    service_.metrics().observeControlLatency(secondsSince(state_received_));
  }
  startRead();
}

void ControlSession::write() {
  bool own_buffer = false;
  out_.Clear();  // the serializer writes into an empty buffer only (the last write is done)
  if (!grpc::SerializationTraits<v1::ControlResponse>::Serialize(response_, &out_, &own_buffer).ok()) {
    finish({grpc::StatusCode::INTERNAL, "response: cannot serialize"});
    return;
  }
  write_started_ = std::chrono::steady_clock::now();
  StartWrite(&out_);
}

void ControlSession::reject(const grpc::Status& status) {
  service_.metrics().countRejected(status.error_code());
  logLine("session " + id_ + " rejected peer=" + logValue(peer_) + " code=" + statusCodeName(status.error_code()) +
          ": " + logValue(status.error_message(), 256));
  finish(status);
}

void ControlSession::finish(const grpc::Status& status) {
  std::lock_guard<std::mutex> lock(finish_mutex_);
  if (finished_) return;
  finished_ = true;
  Finish(status);
}

void ControlSession::OnDone() {
  if (admission_id_ != 0) service_.admission().release(admission_id_);
  if (controller_) {
    service_.metrics().sessionEnded();
    logLine("session " + id_ + " end commands=" + std::to_string(commands_) +
            " deadline_misses=" + std::to_string(deadline_misses_));
  }
  delete this;
}

}  // namespace mppi::service
