#pragma once
// mppi.v1.PrimitiveService: Query answers from the live in-memory index (never waits for a
// curator); Get, List and Stats read the file through one read-only connection, reopened when
// the index finds the file replaced. A file that cannot be read gives DATA_LOSS naming the
// file and SQLite's error on Get, List and Stats (logged, counted); Query keeps answering from
// the last snapshot that loaded, so drones in flight keep their guidance.
#include <SQLiteCpp/Database.h>

#include <functional>
#include <memory>
#include <mutex>
#include <string>

#include "db/primitive_index.hpp"
#include "db/primitive_store.hpp"
#include "mppi/v1/primitives.grpc.pb.h"
#include "server/service/mission_queue.hpp"
#include "server/service/service_metrics.hpp"

namespace mppi::service {

class PrimitiveService final : public v1::PrimitiveService::CallbackService {
 public:
  /// The most wall time one PrepareMission's solving may take (and never past its deadline).
  static constexpr double kMissionBudgetS = 300.0;
  /// The loosest course flight a PrepareMission may ask for [m].
  static constexpr double kMaxCourseToleranceM = 10.0;
  /// Opens `path` read-only; throws std::runtime_error when it is not a primitive database.
  PrimitiveService(const std::string& path, ServiceMetrics* metrics);
  /// Names the peers in rejection logs as ServiceOptions::peer_name does for sessions.
  void setPeerName(std::function<std::string(const std::string&)> peer_name) { peer_name_ = std::move(peer_name); }

  grpc::ServerUnaryReactor* QueryPrimitive(grpc::CallbackServerContext* ctx, const v1::QueryPrimitiveRequest* request,
                                           v1::QueryPrimitiveResponse* response) override;
  grpc::ServerUnaryReactor* GetPrimitive(grpc::CallbackServerContext* ctx, const v1::GetPrimitiveRequest* request,
                                         v1::GetPrimitiveResponse* response) override;
  grpc::ServerUnaryReactor* ListPrimitives(grpc::CallbackServerContext* ctx, const v1::ListPrimitivesRequest* request,
                                           v1::ListPrimitivesResponse* response) override;
  grpc::ServerUnaryReactor* GetPrimitiveStats(grpc::CallbackServerContext* ctx,
                                              const v1::GetPrimitiveStatsRequest* request,
                                              v1::GetPrimitiveStatsResponse* response) override;
  /// Answered from `missions` (setMissionQueue); FAILED_PRECONDITION without one.
  grpc::ServerUnaryReactor* PrepareMission(grpc::CallbackServerContext* ctx, const v1::PrepareMissionRequest* request,
                                           v1::PrepareMissionResponse* response) override;
  /// Where PrepareMission queues its solves; null (the default): the server prepares no missions,
  /// and `why_not` says why in the refusal.
  void setMissionQueue(MissionQueue* missions, std::string why_not = "") {
    missions_ = missions;
    no_missions_reason_ = std::move(why_not);
  }

  db::LivePrimitiveIndex& index() { return index_; }

 private:
  grpc::ServerUnaryReactor* finish(grpc::CallbackServerContext* ctx, const grpc::Status& status);
  /// PrepareMission's status and response for a mission's result (logged and counted).
  grpc::Status answerMission(const MissionResult& r, const std::string& name, const std::string& peer,
                             v1::PrepareMissionResponse* resp);
  /// The caller as the logs name it (setPeerName).
  std::string peerName(grpc::CallbackServerContext* ctx) const;
  /// Logs and counts a refused call (finish() does it for the calls answered at once).
  void logRejection(grpc::CallbackServerContext* ctx, const grpc::Status& status);
  /// Runs `read` on the store under its lock, reopening it first when the path names another file;
  /// an exception from SQLite becomes DATA_LOSS.
  grpc::Status readStore(const std::function<grpc::Status(db::PrimitiveStore&)>& read);

  db::LivePrimitiveIndex index_;
  std::mutex store_mutex_;
  std::unique_ptr<db::PrimitiveStore> store_;
  db::FileIdentity store_file_;  ///< the file store_ has open
  ServiceMetrics* metrics_;
  std::function<std::string(const std::string&)> peer_name_;
  MissionQueue* missions_ = nullptr;
  std::string no_missions_reason_;
};

}  // namespace mppi::service
