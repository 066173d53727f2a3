#include "server/service/primitive_service.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>

#include "core/preset_settings.hpp"
#include "db/track_seeding.hpp"
#include "proto/wire/wire.hpp"
#include "server/service/log.hpp"
#include "server/service/request_validation.hpp"

namespace mppi::service {
namespace {

constexpr double kMaxLegM = db::kMaxTripletLegM;  ///< primitives span 3-6 m; the fallback samples every leg
constexpr double kMinFallbackSpeed = 0.5;  ///< m/s

void fillTrajectory(std::int64_t id, const std::string& model, float step, const std::vector<core::State>& states,
                    const std::vector<core::Control>& controls, const std::vector<db::RotorThrusts>& rotors,
                    v1::PrimitiveTrajectory* out) {
  out->set_primitive_id(id);
  out->set_model(model);
  out->set_time_step_s(step);
  out->set_sample_count(static_cast<std::uint32_t>(states.size()));
  const float* s = reinterpret_cast<const float*>(states.data());
  out->mutable_states()->Add(s, s + 13 * states.size());
  const float* c = reinterpret_cast<const float*>(controls.data());
  out->mutable_controls()->Add(c, c + 4 * controls.size());
  for (const auto& r : rotors) out->mutable_rotor_thrusts_n()->Add(r.begin(), r.end());
}

/// A mission's legs are at least this long, as a triplet's (db::tripletProblem): a repeated (or
/// all but repeated) waypoint has no time-optimal flight (the fuzzer's zero legs failed in the
/// solver and the store with messages about bounds and CHECK constraints, and w1 = w2 = w3 was
/// answered with a stored primitive flying off somewhere); 0.2 m is four of the seeding
/// tolerance's 0.05 m.
constexpr double kMinLegM = db::kMinTripletLegM;
/// Its waypoints keep this far inside the state bound: the solved flight overshoots a waypoint
/// (about a metre at 10 m/s) and every stored row must lie within +-kMaxAbsPositionM, so a course
/// at the bound was accepted and then failed while storing.
constexpr double kMissionBoundMarginM = 100.0;
constexpr int kMaxMissionWaypoints = 64;  ///< 62 triplets, about a minute of solving on one core
constexpr size_t kMaxMissionName = 100;

/// "mission-" and a hash of the model and the course (its obstacles at the clearance the
/// primitives keep from them), so that the same course asked again without a name is found stored.
std::string missionName(const std::string& model, const core::Track& track, double obstacle_clearance_m) {
  char buf[32];
  std::snprintf(
      buf, sizeof buf, "mission-%016llx",
      static_cast<unsigned long long>(db::courseHash(track.start, track.waypoints.data(), track.waypoints.size(),
                                                     model + db::obstacleKey(track.obstacles, obstacle_clearance_m))));
  return buf;
}

/// The course of a PrepareMission request, or why it is refused (""). `params`: how it will be
/// solved, which an unnamed mission's name includes.
std::string parseMission(const v1::PrepareMissionRequest& req, const db::SeedParams& params, core::Track* track) {
  const double bound = RequestLimits{}.max_abs_position_m - kMissionBoundMarginM;
  if (!req.has_start_m()) return "start_m is required";
  if (!finiteWithin(req.start_m(), bound))
    return "start_m must be finite with coordinates within +-" + std::to_string(static_cast<int>(bound)) + " m";
  const int n = req.waypoints_m_size();
  if (n < 3 || n > kMaxMissionWaypoints)
    return "waypoints_m: " + std::to_string(n) + " given; a mission has 3.." + std::to_string(kMaxMissionWaypoints);
  track->start = wire::fromProto(req.start_m());
  for (int i = 0; i < n; ++i) {
    if (!finiteWithin(req.waypoints_m(i), bound))
      return "waypoints_m[" + std::to_string(i) + "] must be finite with coordinates within +-" +
             std::to_string(static_cast<int>(bound)) + " m";
    track->waypoints.push_back(wire::fromProto(req.waypoints_m(i)));
    const core::Vec3 before = i == 0 ? track->start : track->waypoints[i - 1];
    const double leg = core::norm(track->waypoints[i] - before);
    if (leg > kMaxLegM) return "waypoints_m[" + std::to_string(i) + "]: consecutive waypoints at most 100 m apart";
    if (leg < kMinLegM) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "]: %.3g m from %s; a mission's consecutive waypoints are at least %.1f m apart",
                    leg, i == 0 ? "start_m" : "the waypoint before", kMinLegM);
      return "waypoints_m[" + std::to_string(i) + buf;
    }
  }
  if (const grpc::Status st = parseMissionObstacles(req, RequestLimits{}, &track->obstacles); !st.ok())
    return st.error_message();
  if (req.name().size() > kMaxMissionName) return "name: at most " + std::to_string(kMaxMissionName) + " bytes (UTF-8)";
  for (const char c : req.name())
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) return "name: no control characters";
  track->name = req.name().empty() ? missionName(params.model, *track, params.obstacle_clearance_m) : req.name();
  return "";
}

v1::MissionTripletStatus toProto(const db::SeedOutcome& o) {
  if (o.already_there) return v1::MISSION_TRIPLET_STATUS_ALREADY_THERE;
  return o.stored ? v1::MISSION_TRIPLET_STATUS_STORED : v1::MISSION_TRIPLET_STATUS_FAILED;
}

v1::PrimitiveSource toProto(db::QuerySource s) {
  switch (s) {
    case db::QuerySource::kBin:
      return v1::PRIMITIVE_SOURCE_BIN;
    case db::QuerySource::kNeighbourBin:
      return v1::PRIMITIVE_SOURCE_NEIGHBOUR_BIN;
    default:
      return v1::PRIMITIVE_SOURCE_LINEAR_INTERPOLATION;
  }
}

}  // namespace

PrimitiveService::PrimitiveService(const std::string& path, ServiceMetrics* metrics)
    : index_(path, std::chrono::milliseconds(200),
             [path, metrics](const std::string& error) {
               logLine(error.empty() ? "primitive database " + path + " loads again"
                                     : (error.rfind("primitive database ", 0) == 0
                                            ? error
                                            : "primitive database " + path + ": " + error) +
                                           "; serving the last good copy");
               if (metrics) metrics->setPrimitiveIndexStale(!error.empty());
             }),
      store_(std::make_unique<db::PrimitiveStore>(path, db::OpenMode::kReadOnly)),
      store_file_(db::fileIdentityOf(path)),
      metrics_(metrics) {}

grpc::Status PrimitiveService::readStore(const std::function<grpc::Status(db::PrimitiveStore&)>& read) {
  std::lock_guard<std::mutex> lock(store_mutex_);
  try {
    const db::FileIdentity now = db::fileIdentityOf(index_.path());
    // A file gone (moved away, deleted) is still open here: its last content answers, as the
    // live index keeps serving its last snapshot (index_error says so). It answered DATA_LOSS.
    if (now.exists && now != store_file_) {  // replaced (mv): open the new file; a bad one fails every call until fixed
      store_ = std::make_unique<db::PrimitiveStore>(index_.path(), db::OpenMode::kReadOnly);
      store_file_ = now;
      logLine("primitive database " + index_.path() + " was replaced; reopened");
    }
    return read(*store_);
  } catch (const std::exception& e) {
    return {grpc::StatusCode::DATA_LOSS, "primitive database " + index_.path() + " cannot be read: " + e.what()};
  }
}

std::string PrimitiveService::peerName(grpc::CallbackServerContext* ctx) const {
  return peer_name_ ? peer_name_(ctx->peer()) : ctx->peer();
}

void PrimitiveService::logRejection(grpc::CallbackServerContext* ctx, const grpc::Status& status) {
  if (status.ok()) return;
  if (metrics_) metrics_->countRejected(status.error_code());
  logLine("primitive request rejected peer=" + logValue(peerName(ctx)) +
          " code=" + statusCodeName(status.error_code()) + ": " + logValue(status.error_message(), 256));
}

grpc::ServerUnaryReactor* PrimitiveService::finish(grpc::CallbackServerContext* ctx, const grpc::Status& status) {
  logRejection(ctx, status);
  auto* reactor = ctx->DefaultReactor();
  reactor->Finish(status);
  return reactor;
}

grpc::ServerUnaryReactor* PrimitiveService::QueryPrimitive(grpc::CallbackServerContext* ctx,
                                                           const v1::QueryPrimitiveRequest* req,
                                                           v1::QueryPrimitiveResponse* resp) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!req->has_w1_m() || !req->has_w2_m() || !req->has_w3_m())
    return finish(ctx, {grpc::StatusCode::INVALID_ARGUMENT, "w1_m, w2_m and w3_m are required"});
  // Bounded like the control session's waypoints, and the triplet short enough that the linear
  // fallback stays small (w2 1e5 m away took 5.9 s and a 170 MB reply; 1e300 gave NaN states).
  const double bound = RequestLimits{}.max_abs_position_m;
  if (!finiteWithin(req->w1_m(), bound) || !finiteWithin(req->w2_m(), bound) || !finiteWithin(req->w3_m(), bound))
    return finish(ctx,
                  {grpc::StatusCode::INVALID_ARGUMENT, "w1_m, w2_m, w3_m must be finite with coordinates within +-" +
                                                           std::to_string(static_cast<int>(bound)) + " m"});
  const core::Vec3 w1 = wire::fromProto(req->w1_m()), w2 = wire::fromProto(req->w2_m()),
                   w3 = wire::fromProto(req->w3_m());
  if (const std::string problem = db::tripletProblem(w1, w2, w3); !problem.empty())
    return finish(ctx, {grpc::StatusCode::INVALID_ARGUMENT, "w1_m, w2_m, w3_m: " + problem});
  const double speed = req->fallback_speed_m_s() == 0.0 ? 4.0 : req->fallback_speed_m_s();
  // At least 0.5 m/s: a 100 m leg is then at most 20000 samples. A positive double below float's
  // range (the fuzzer's 1e-300) became 0 and the sample count infinite (UBSan: inf to int).
  if (!std::isfinite(speed) || speed < kMinFallbackSpeed || speed > 50.0)
    return finish(ctx, {grpc::StatusCode::INVALID_ARGUMENT, "fallback_speed_m_s must be in [0.5, 50] (0: 4 m/s)"});
  const auto index = index_.snapshot();
  if (!index->hasModel(req->model()))
    return finish(
        ctx, {grpc::StatusCode::NOT_FOUND, "model: no primitives for drone model '" + logValue(req->model()) + "'"});
  const db::QueryResult r = index->query(req->model(), w1, w2, w3, static_cast<float>(speed));
  resp->set_source(toProto(r.source));
  resp->set_rotation_rad(r.rotation_rad);
  resp->set_w3_distance_m(r.w3_distance_m);
  resp->set_w2_index(static_cast<std::uint32_t>(r.w2_index));
  resp->set_w3_index(static_cast<std::uint32_t>(r.w3_index));
  fillTrajectory(r.primitive_id, req->model(), r.time_step_s, r.states, r.controls, r.rotor_thrusts,
                 resp->mutable_trajectory());
  if (metrics_)
    metrics_->observePrimitiveQuery(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  return finish(ctx, grpc::Status::OK);
}

grpc::ServerUnaryReactor* PrimitiveService::GetPrimitive(grpc::CallbackServerContext* ctx,
                                                         const v1::GetPrimitiveRequest* req,
                                                         v1::GetPrimitiveResponse* resp) {
  std::optional<db::Primitive> p;
  const grpc::Status read = readStore([&](db::PrimitiveStore& store) {
    p = store.get(req->primitive_id());
    return grpc::Status::OK;
  });
  if (!read.ok()) return finish(ctx, read);
  if (!p)
    return finish(ctx,
                  {grpc::StatusCode::NOT_FOUND, "primitive_id " + std::to_string(req->primitive_id()) + " not found"});
  fillTrajectory(p->id, p->model, p->time_step_s, p->states, p->controls, p->rotor_thrusts, resp->mutable_trajectory());
  for (const auto& w : p->waypoints) wire::toProto(w, resp->add_waypoints_m());
  resp->set_solver(p->provenance.solver);
  resp->set_tolerance_m(p->provenance.tolerance_m);
  resp->set_seed(p->provenance.seed);
  resp->set_compute_time_s(p->provenance.compute_time_s);
  return finish(ctx, grpc::Status::OK);
}

grpc::ServerUnaryReactor* PrimitiveService::ListPrimitives(grpc::CallbackServerContext* ctx,
                                                           const v1::ListPrimitivesRequest* req,
                                                           v1::ListPrimitivesResponse* resp) {
  db::ListFilter f;
  f.model = req->model();
  f.limit = req->page_size() == 0 ? 100 : req->page_size();
  if (f.limit < 1 || f.limit > 1000)
    return finish(ctx, {grpc::StatusCode::INVALID_ARGUMENT, "page_size must be in [1, 1000]"});
  for (double v : {req->min_duration_s(), req->max_duration_s(), req->min_length_m(), req->max_length_m()})
    if (!std::isfinite(v) || v < 0.0)
      return finish(ctx, {grpc::StatusCode::INVALID_ARGUMENT, "duration and length filters must be finite and >= 0"});
  f.min_duration_s = static_cast<float>(req->min_duration_s());
  if (req->max_duration_s() > 0.0) f.max_duration_s = static_cast<float>(req->max_duration_s());
  f.min_length_m = static_cast<float>(req->min_length_m());
  if (req->max_length_m() > 0.0) f.max_length_m = static_cast<float>(req->max_length_m());
  if (!req->page_token().empty()) {
    try {
      size_t used = 0;
      // Only what next_page_token holds: an id's digits (stoll also took "-5", " 5" and "+5").
      if (req->page_token().find_first_not_of("0123456789") != std::string::npos)
        throw std::invalid_argument("not digits");
      f.after_id = std::stoll(req->page_token(), &used);
      if (used != req->page_token().size()) throw std::invalid_argument("trailing characters");
    } catch (const std::exception&) {
      return finish(ctx, {grpc::StatusCode::INVALID_ARGUMENT, "page_token is not one this server issued"});
    }
  }
  std::vector<db::PrimitiveSummary> rows;
  const grpc::Status read = readStore([&](db::PrimitiveStore& store) {
    rows = store.list(f);
    return grpc::Status::OK;
  });
  if (!read.ok()) return finish(ctx, read);
  for (const auto& r : rows) {
    auto* s = resp->add_primitives();
    s->set_primitive_id(r.id);
    s->set_model(r.model);
    s->set_duration_s(r.duration_s);
    s->set_length_m(r.length_m);
    s->set_sample_count(static_cast<std::uint32_t>(r.state_count));
  }
  if (static_cast<int>(rows.size()) == f.limit) resp->set_next_page_token(std::to_string(rows.back().id));
  return finish(ctx, grpc::Status::OK);
}

grpc::ServerUnaryReactor* PrimitiveService::GetPrimitiveStats(grpc::CallbackServerContext* ctx,
                                                              const v1::GetPrimitiveStatsRequest* req,
                                                              v1::GetPrimitiveStatsResponse* resp) {
  bool found = req->model().empty();
  const grpc::Status read = readStore([&](db::PrimitiveStore& store) {
    for (const auto& m : store.models()) {
      if (!req->model().empty() && m.drone.name != req->model()) continue;
      found = true;
      const auto s = store.stats(m.drone.name);
      auto* out = resp->add_models();
      out->set_model(s.model);
      out->set_primitives(s.primitives);
      out->set_samples(s.states);
      out->set_bins_filled(s.bins_filled);
      out->set_bin_rows(s.bin_rows);
      out->set_alpha_xy_m(s.bins.alpha_xy_m);
      out->set_alpha_z_m(s.bins.alpha_z_m);
      out->set_range_xy_max_m(s.range_xy_max_m);
      out->set_range_z_min_m(s.range_z_min_m);
      out->set_range_z_max_m(s.range_z_max_m);
    }
    return grpc::Status::OK;
  });
  if (!read.ok()) return finish(ctx, read);
  resp->set_index_data_version(index_.snapshot()->dataVersion());
  resp->set_index_error(index_.lastError());
  if (!found) return finish(ctx, {grpc::StatusCode::NOT_FOUND, "model '" + logValue(req->model()) + "' not found"});
  return finish(ctx, grpc::Status::OK);
}

grpc::Status PrimitiveService::answerMission(const MissionResult& r, const std::string& name, const std::string& peer,
                                             v1::PrepareMissionResponse* resp) {
  grpc::Status status;
  switch (r.failure) {
    case MissionResult::Failure::kNone:
      break;
    case MissionResult::Failure::kRefused:
      status = {grpc::StatusCode::FAILED_PRECONDITION, r.message};
      break;
    case MissionResult::Failure::kFailed:
      status = {grpc::StatusCode::INTERNAL, "mission " + name + ": " + r.message};
      break;
    case MissionResult::Failure::kSolverGone:
      status = {grpc::StatusCode::UNAVAILABLE, "mission " + name + ": " + r.message};
      break;
    case MissionResult::Failure::kCancelled:
      status = {grpc::StatusCode::CANCELLED, "mission " + name + ": " + r.message};
      break;
  }
  int stored = 0, there = 0, failed = 0;
  std::string course_flight = "none";  // the whole course's flight: stored, already_there, failed or none
  std::string first_failure;           // for the log: the operator saw "failed=2" and no reason
  for (const db::SeedOutcome& o : r.outcomes) {
    const bool course = o.triplet == db::kCourseOutcome;
    if (!o.stored && !o.already_there && first_failure.empty())
      first_failure = (course ? std::string("whole course") : "triplet " + std::to_string(o.triplet)) + ": " + o.reason;
    v1::MissionTriplet* t = course ? resp->mutable_course_flight() : resp->add_triplets();
    t->set_first_waypoint(course ? 0u : static_cast<std::uint32_t>(o.triplet));
    t->set_status(toProto(o));
    t->set_primitive_id(o.primitive_id);
    t->set_flight_time_s(o.flight_time_s);
    t->set_reason(o.reason);
    if (course)
      course_flight = o.already_there ? "already_there" : o.stored ? "stored" : "failed";
    else
      (o.already_there ? there : o.stored ? stored : failed)++;
  }
  resp->set_name(name);
  resp->set_wall_s(r.wall_s);
  resp->set_index_data_version(index_.snapshot()->dataVersion());
  if (metrics_) metrics_->observeMissionPreparation(status.ok() && failed == 0, r.wall_s);
  if (status.ok()) {
    char buf[160];
    std::snprintf(buf, sizeof buf, " stored=%d already_there=%d failed=%d course_flight=%s wall_s=%.1f", stored, there,
                  failed, course_flight.c_str(), r.wall_s);
    logLine("mission prepared peer=" + logValue(peer) + " name=" + logValue(name) + buf +
            (first_failure.empty() ? "" : " first failure: " + logValue(first_failure, 200)));
  }
  return status;
}

grpc::ServerUnaryReactor* PrimitiveService::PrepareMission(grpc::CallbackServerContext* ctx,
                                                           const v1::PrepareMissionRequest* req,
                                                           v1::PrepareMissionResponse* resp) {
  db::SeedParams params;
  params.model = req->model();
  // A triplet solves in about a second; a minute bounds a pathological one, so that one mission
  // cannot hold the queue for hours (the default is the generator's 600 s per stage).
  params.solver.max_cpu_seconds = 60.0;
  // And the whole mission: 300 s, never past the caller's deadline (after it nobody reads the
  // answer, and the next mission waits).
  params.max_wall_s = kMissionBudgetS;
  if (ctx->deadline() != std::chrono::system_clock::time_point::max())
    params.deadline_unix_s = std::chrono::duration<double>(ctx->deadline().time_since_epoch()).count();
  // The whole course's flight too (db/course_flight.hpp), for sessions with course_flight_time_scale.
  if (!std::isfinite(req->course_tolerance_m()) || req->course_tolerance_m() < 0.0 ||
      req->course_tolerance_m() > kMaxCourseToleranceM)
    return finish(ctx, {grpc::StatusCode::INVALID_ARGUMENT,
                        "course_tolerance_m must be finite, 0 (the model's default) "
                        "or up to 10 m"});
  params.course_tolerance_m =
      req->course_tolerance_m() > 0.0 ? req->course_tolerance_m() : core::defaultCourseTolerance(req->model());
  core::Track track;
  if (const std::string error = parseMission(*req, params, &track); !error.empty())
    return finish(ctx, {grpc::StatusCode::INVALID_ARGUMENT, error});
  if (!index_.snapshot()->hasModel(req->model()))
    return finish(
        ctx, {grpc::StatusCode::NOT_FOUND, "model: no drone model '" + logValue(req->model()) + "' in the database"});
  if (!missions_)
    return finish(ctx,
                  {grpc::StatusCode::FAILED_PRECONDITION, "this server prepares no missions: " + no_missions_reason_});
  const std::string name = track.name;
  const std::string peer = peerName(ctx);
  auto* reactor = ctx->DefaultReactor();
  const bool queued = missions_->submit(
      std::move(track), params,
      [this, ctx, reactor, resp, name, peer](const MissionResult& r) {
        grpc::Status status;
        try {
          status = answerMission(r, name, peer, resp);
        } catch (const std::exception& e) {  // the reactor is finished whatever happens
          status = {grpc::StatusCode::INTERNAL, "mission " + name + ": " + e.what()};
        }
        logRejection(ctx, status);
        reactor->Finish(status);
      },
      [ctx] { return ctx->IsCancelled(); });
  if (!queued) {
    const grpc::Status busy{grpc::StatusCode::RESOURCE_EXHAUSTED,
                            "too many missions waiting for the solver; try later"};
    logRejection(ctx, busy);
    reactor->Finish(busy);
  }
  return reactor;
}

}  // namespace mppi::service
