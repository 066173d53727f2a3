#include "client/mission_client.hpp"

#include <cstdio>
#include <ostream>

#include "proto/wire/wire.hpp"

namespace mppi::client {

grpc::Status prepareMission(grpc::Channel& channel, const core::Track& track, const std::string& model,
                            MissionSummary* summary, std::chrono::seconds timeout) {
  auto stub = v1::PrimitiveService::NewStub(std::shared_ptr<grpc::Channel>(&channel, [](grpc::Channel*) {}));
  v1::PrepareMissionRequest request;
  request.set_model(model);
  request.set_name(track.name);
  wire::toProto(track.start, request.mutable_start_m());
  for (const core::Vec3& w : track.waypoints) wire::toProto(w, request.add_waypoints_m());
  for (const core::Obstacle& o : track.obstacles) wire::addObstacle(o, &request);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + timeout);
  v1::PrepareMissionResponse response;
  grpc::Status status = stub->PrepareMission(&context, request, &response);
  *summary = {};
  for (const v1::MissionTriplet& t : response.triplets()) {
    if (t.status() == v1::MISSION_TRIPLET_STATUS_STORED) ++summary->stored;
    if (t.status() == v1::MISSION_TRIPLET_STATUS_ALREADY_THERE) ++summary->already_there;
    if (t.status() == v1::MISSION_TRIPLET_STATUS_FAILED) ++summary->failed;
  }
  summary->course_flight_asked = response.has_course_flight();
  if (response.has_course_flight()) {
    summary->course_flight_stored = response.course_flight().status() == v1::MISSION_TRIPLET_STATUS_STORED ||
                                    response.course_flight().status() == v1::MISSION_TRIPLET_STATUS_ALREADY_THERE;
    summary->course_flight_time_s = response.course_flight().flight_time_s();
    summary->course_flight_reason = response.course_flight().reason();
  }
  summary->wall_s = response.wall_s();
  return status;
}

bool prepareMissions(grpc::Channel& channel, const std::vector<core::Track>& tracks, const std::string& model,
                     std::ostream& log) {
  for (const core::Track& track : tracks) {
    log << "preparing " << track.name << " for " << model << " (" << track.waypoints.size() - 2
        << " triplets, solved on the server unless stored already) ..." << std::endl;
    MissionSummary s;
    const grpc::Status status = prepareMission(channel, track, model, &s);
    if (!status.ok()) {
      // A server without --primitive-db does not register PrimitiveService, and gRPC answers
      // UNIMPLEMENTED with no message of its own.
      const std::string why = status.error_code() == grpc::StatusCode::UNIMPLEMENTED && status.error_message().empty()
                                  ? "the server serves no primitive database (start it with --primitive-db FILE)"
                                  : status.error_message();
      log << "prepare " << track.name << ": " << why << " (code " << status.error_code() << ")" << std::endl;
      return false;
    }
    char line[240];
    std::snprintf(line, sizeof line, "prepared %s for %s: %d stored, %d already there, %d failed, %.1f s",
                  track.name.c_str(), model.c_str(), s.stored, s.already_there, s.failed, s.wall_s);
    log << line;
    if (s.course_flight_stored)
      log << "; whole course " << s.course_flight_time_s << " s time-optimal";
    else if (s.course_flight_asked)  // an older server has none to tell
      log << "; whole course not solved: " << s.course_flight_reason;
    log << std::endl;
  }
  return true;
}

CLI::Option* addPrepareMissionFlag(CLI::App& app, bool& prepare) {
  return app.add_flag("--prepare-mission", prepare,
                      "before flying, have the server solve each track's own primitives into its database "
                      "(PrimitiveService.PrepareMission; a rerun finds them stored)");
}

}  // namespace mppi::client
