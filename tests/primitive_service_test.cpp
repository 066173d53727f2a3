// mppi.v1.PrimitiveService on loopback: answers, paging, and the status codes of bad input.
#include <gtest/gtest.h>

#include <unistd.h>
#include <functional>

#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include "client/control_client.hpp"
#include "mppi/v1/primitives.grpc.pb.h"
#include "server/service/primitive_service.hpp"
#include "tests/support/loopback_server.hpp"
#include "tests/support/synthetic_primitives.hpp"
#include "tests/support/test_factories.hpp"

namespace mppi {
namespace {

namespace fs = std::filesystem;

class PrimitiveServiceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = (fs::temp_directory_path() / ("mppi-prim-svc-" + std::to_string(::getpid()) + ".db")).string();
    fs::remove(path_);
    ids_ = test::writeSyntheticDatabase(path_, 30, 1);
    service_ = std::make_unique<service::PrimitiveService>(path_, &metrics_);
    server_ = std::make_unique<test::LoopbackServer>(service_.get());
    stub_ = v1::PrimitiveService::NewStub(client::connect(server_->address()));
  }
  void TearDown() override {
    server_.reset();
    service_.reset();
    fs::remove(path_);
    fs::remove(path_ + "-wal");
    fs::remove(path_ + "-shm");
  }
  /// The server's gauge `name` as /metrics would show it.
  double gauge(const std::string& name) {
    for (const auto& family : metrics_.registry()->Collect())
      if (family.name == name && !family.metric.empty()) return family.metric.front().gauge.value;
    return -1.0;
  }
  /// Waits for the index's own poller (200 ms) to have reported, at most 60 s (a loaded machine).
  bool waitForGauge(const std::string& name, double value) {
    for (int i = 0; i < 3000 && gauge(name) != value; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    return gauge(name) == value;
  }
  static void set(v1::Vector3* v, double x, double y, double z) {
    v->set_x(x);
    v->set_y(y);
    v->set_z(z);
  }

  std::string path_;
  std::vector<std::int64_t> ids_;
  service::ServiceMetrics metrics_{"test"};
  std::unique_ptr<service::PrimitiveService> service_;
  std::unique_ptr<test::LoopbackServer> server_;
  std::unique_ptr<v1::PrimitiveService::Stub> stub_;
};

TEST_F(PrimitiveServiceTest, QueryReturnsATrajectoryStartingAtW1) {
  db::PrimitiveStore store(path_, db::OpenMode::kReadOnly);
  const auto p = *store.get(ids_[3]);
  v1::QueryPrimitiveRequest req;
  req.set_model("thesis-sim");
  // The primitive's own waypoints, shifted: it must come back (or one at least as close).
  set(req.mutable_w1_m(), 5.0, 5.0, 5.0);
  set(req.mutable_w2_m(), 5.0 + p.waypoints[1].x - p.waypoints[0].x, 5.0 + p.waypoints[1].y - p.waypoints[0].y,
      5.0 + p.waypoints[1].z - p.waypoints[0].z);
  set(req.mutable_w3_m(), 5.0 + p.waypoints[2].x - p.waypoints[0].x, 5.0 + p.waypoints[2].y - p.waypoints[0].y,
      5.0 + p.waypoints[2].z - p.waypoints[0].z);
  grpc::ClientContext ctx;
  v1::QueryPrimitiveResponse resp;
  ASSERT_TRUE(stub_->QueryPrimitive(&ctx, req, &resp).ok());
  EXPECT_NE(resp.source(), v1::PRIMITIVE_SOURCE_LINEAR_INTERPOLATION);
  const auto& t = resp.trajectory();
  ASSERT_EQ(t.states_size(), static_cast<int>(13 * t.sample_count()));
  ASSERT_EQ(t.controls_size(), static_cast<int>(4 * t.sample_count()));
  EXPECT_NEAR(t.states(0), 5.0f, 1e-4f);
  EXPECT_NEAR(t.states(2), 5.0f, 1e-4f);
  EXPECT_LT(resp.w3_distance_m(), 0.5);
}

TEST_F(PrimitiveServiceTest, GetListAndStats) {
  {
    grpc::ClientContext ctx;
    v1::GetPrimitiveRequest req;
    req.set_primitive_id(ids_[0]);
    v1::GetPrimitiveResponse resp;
    ASSERT_TRUE(stub_->GetPrimitive(&ctx, req, &resp).ok());
    EXPECT_EQ(resp.trajectory().primitive_id(), ids_[0]);
    EXPECT_EQ(resp.waypoints_m_size(), 3);
    EXPECT_EQ(resp.solver(), "synthetic-catmull-rom");
  }
  std::vector<std::int64_t> seen;
  std::string token;
  do {  // pages of 7 cover all 30 once
    grpc::ClientContext ctx;
    v1::ListPrimitivesRequest req;
    req.set_model("thesis-sim");
    req.set_page_size(7);
    req.set_page_token(token);
    v1::ListPrimitivesResponse resp;
    ASSERT_TRUE(stub_->ListPrimitives(&ctx, req, &resp).ok());
    for (const auto& p : resp.primitives()) seen.push_back(p.primitive_id());
    token = resp.next_page_token();
  } while (!token.empty());
  EXPECT_EQ(seen, ids_);
  grpc::ClientContext ctx;
  v1::GetPrimitiveStatsResponse stats;
  ASSERT_TRUE(stub_->GetPrimitiveStats(&ctx, v1::GetPrimitiveStatsRequest{}, &stats).ok());
  ASSERT_GE(stats.models_size(), 1);
  EXPECT_EQ(stats.models(0).primitives(), 30);
  EXPECT_GT(stats.models(0).bins_filled(), 10);
}

TEST_F(PrimitiveServiceTest, BadInputGetsInvalidArgumentOrNotFound) {
  auto query = [&](const std::string& model, double x) {
    v1::QueryPrimitiveRequest req;
    req.set_model(model);
    set(req.mutable_w1_m(), 0, 0, 0);
    set(req.mutable_w2_m(), x, 0, 0);
    set(req.mutable_w3_m(), 4, 3, 0);
    grpc::ClientContext ctx;
    v1::QueryPrimitiveResponse resp;
    return stub_->QueryPrimitive(&ctx, req, &resp).error_code();
  };
  EXPECT_EQ(query("thesis-sim", std::numeric_limits<double>::quiet_NaN()), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(query("thesis-sim", 1e5), grpc::StatusCode::INVALID_ARGUMENT);    // took 5.9 s and 170 MB
  EXPECT_EQ(query("thesis-sim", 1e300), grpc::StatusCode::INVALID_ARGUMENT);  // gave NaN states
  EXPECT_EQ(query("thesis-sim", 150.0), grpc::StatusCode::INVALID_ARGUMENT);  // a leg over 100 m
  EXPECT_EQ(query("no-such-drone", 4.0), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(query(std::string(9000, 'm'), 4.0), grpc::StatusCode::NOT_FOUND);  // was RESOURCE_EXHAUSTED
  EXPECT_EQ(query("thesis-sim", 0.1), grpc::StatusCode::INVALID_ARGUMENT);     // w1 and w2 all but the same
  EXPECT_EQ(query("thesis-sim", 4.0), grpc::StatusCode::OK);
  // Found by primitive_request_fuzz: a positive speed below float's range (1e-300) became 0 and
  // the fallback's sample count infinite (UB). Now refused, as is any below 0.5 m/s.
  for (double speed : {1e-300, 0.1, -1.0, 51.0}) {
    v1::QueryPrimitiveRequest req;
    req.set_model("thesis-sim");
    set(req.mutable_w1_m(), 0, 0, 0);
    set(req.mutable_w2_m(), 4, 0, 0);
    set(req.mutable_w3_m(), 4, 3, 0);
    req.set_fallback_speed_m_s(speed);
    grpc::ClientContext ctx;
    v1::QueryPrimitiveResponse resp;
    EXPECT_EQ(stub_->QueryPrimitive(&ctx, req, &resp).error_code(), grpc::StatusCode::INVALID_ARGUMENT) << speed;
  }
  {
    grpc::ClientContext ctx;
    v1::QueryPrimitiveRequest req;  // no waypoints at all
    req.set_model("thesis-sim");
    v1::QueryPrimitiveResponse resp;
    EXPECT_EQ(stub_->QueryPrimitive(&ctx, req, &resp).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  }
  {
    grpc::ClientContext ctx;
    v1::GetPrimitiveRequest req;
    req.set_primitive_id(999999);
    v1::GetPrimitiveResponse resp;
    EXPECT_EQ(stub_->GetPrimitive(&ctx, req, &resp).error_code(), grpc::StatusCode::NOT_FOUND);
  }
  for (const auto& [size, token] :
       {std::pair{5000, std::string{}}, std::pair{10, std::string{"abc"}}, std::pair{10, std::string{"-5"}},
        std::pair{10, std::string{" 5"}}, std::pair{10, std::string{"+5"}}}) {
    grpc::ClientContext ctx;
    v1::ListPrimitivesRequest req;
    req.set_page_size(size);
    req.set_page_token(token);
    v1::ListPrimitivesResponse resp;
    EXPECT_EQ(stub_->ListPrimitives(&ctx, req, &resp).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  }
}

TEST_F(PrimitiveServiceTest, PrepareMissionNamesTheBadFieldAndSaysWhenTheServerSolvesNone) {
  // The solving itself (a forked helper) is tested in seeding_process_tests and mission_prepare.
  auto prepare = [&](const std::string& model, int waypoints, double x, const std::string& name, bool start,
                     std::string* message, const std::function<void(v1::PrepareMissionRequest*)>& edit = {}) {
    v1::PrepareMissionRequest req;
    req.set_model(model);
    req.set_name(name);
    if (start) set(req.mutable_start_m(), -4, 0, 5);
    for (int i = 0; i < waypoints; ++i) set(req.add_waypoints_m(), i == 1 ? x : 4.0 * i, i % 2 ? 3.0 : 0.0, 5.0);
    if (edit) edit(&req);
    grpc::ClientContext ctx;
    v1::PrepareMissionResponse resp;
    const grpc::Status status = stub_->PrepareMission(&ctx, req, &resp);
    *message = status.error_message();
    return status.error_code();
  };
  std::string m;
  EXPECT_EQ(prepare("thesis-sim", 2, 4.0, "", true, &m), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(m.find("waypoints_m: 2 given"), std::string::npos) << m;
  EXPECT_EQ(prepare("thesis-sim", 65, 4.0, "", true, &m), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(prepare("thesis-sim", 4, std::numeric_limits<double>::quiet_NaN(), "", true, &m),
            grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(m.find("waypoints_m[1] must be finite"), std::string::npos) << m;
  EXPECT_EQ(prepare("thesis-sim", 4, 500.0, "", true, &m), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(m.find("at most 100 m apart"), std::string::npos) << m;
  EXPECT_EQ(prepare("thesis-sim", 4, 4.0, "", false, &m), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(m.find("start_m is required"), std::string::npos) << m;
  EXPECT_EQ(prepare("thesis-sim", 4, 4.0, "two\nlines", true, &m), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(prepare("thesis-sim", 4, 4.0, std::string(101, 'n'), true, &m), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(prepare("no-such-drone", 4, 4.0, "", true, &m), grpc::StatusCode::NOT_FOUND);
  // The fuzzer's findings: a 9000-character model name came back whole in the status (gRPC refused
  // the oversized metadata with RESOURCE_EXHAUSTED); the message now quotes a shortened name.
  EXPECT_EQ(prepare(std::string(9000, 'm'), 4, 4.0, "", true, &m), grpc::StatusCode::NOT_FOUND);
  EXPECT_LT(m.size(), 200u) << m;
  // A repeated waypoint has no flight to solve; one at the state bound would be solved and then
  // refused while storing, so a mission keeps 100 m inside it.
  EXPECT_EQ(prepare("thesis-sim", 4, 4.0, "", true, &m,
                    [](v1::PrepareMissionRequest* r) { set(r->mutable_waypoints_m(1), 0.05, 0, 5); }),
            grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(m.find("waypoints_m[1]: 0.05 m from the waypoint before"), std::string::npos) << m;
  EXPECT_NE(m.find("at least 0.2 m apart"), std::string::npos) << m;
  EXPECT_EQ(prepare("thesis-sim", 4, 4.0, "", true, &m,
                    [](v1::PrepareMissionRequest* r) { set(r->mutable_start_m(), 9950, 0, 5); }),
            grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(m.find("start_m must be finite with coordinates within +-9900 m"), std::string::npos) << m;
  // Obstacles are checked as a session's are.
  EXPECT_EQ(prepare("thesis-sim", 4, 4.0, "", true, &m,
                    [](v1::PrepareMissionRequest* r) {
                      v1::SphereObstacle* o = r->add_sphere_obstacles();
                      set(o->mutable_center_m(), 2, 0, 5);
                      o->set_radius_m(0.0);
                    }),
            grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(m.find("request.sphere_obstacles[0].radius_m"), std::string::npos) << m;
  EXPECT_EQ(prepare("thesis-sim", 4, 4.0, "", true, &m,
                    [](v1::PrepareMissionRequest* r) {
                      v1::BoxObstacle* o = r->add_box_obstacles();
                      set(o->mutable_min_m(), 2, 0, 5);
                      set(o->mutable_max_m(), 1, 1, 6);
                    }),
            grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(m.find("min_m must be below max_m"), std::string::npos) << m;
  // The whole course's tolerance: 0 (the model's default) up to 10 m.
  for (const double tolerance : {-0.1, 10.5, std::numeric_limits<double>::quiet_NaN()}) {
    EXPECT_EQ(prepare("thesis-sim", 4, 4.0, "", true, &m,
                      [tolerance](v1::PrepareMissionRequest* r) { r->set_course_tolerance_m(tolerance); }),
              grpc::StatusCode::INVALID_ARGUMENT)
        << tolerance;
    EXPECT_NE(m.find("course_tolerance_m must be finite"), std::string::npos) << m;
  }
  // A good request to a server without the solver: refused, with the reason it was given.
  service_->setMissionQueue(nullptr, "started with --no-mission-solver");
  EXPECT_EQ(prepare("thesis-sim", 4, 4.0, "course", true, &m), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_NE(m.find("prepares no missions: started with --no-mission-solver"), std::string::npos) << m;
}

TEST_F(PrimitiveServiceTest, ARunningServerSeesACuratorsDeleteWithoutARestart) {
  const auto before = service_->index().snapshot()->primitives("thesis-sim");
  {
    SQLite::Database curator(path_, SQLite::OPEN_READWRITE);
    curator.exec("PRAGMA foreign_keys = ON");
    curator.exec("DELETE FROM primitive WHERE id IN (SELECT id FROM primitive ORDER BY duration_s DESC LIMIT 5)");
  }
  // The live index polls every 200 ms; 10 s is only a backstop for a loaded machine.
  for (int i = 0; i < 500 && service_->index().snapshot()->primitives("thesis-sim") == before; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(service_->index().snapshot()->primitives("thesis-sim"), before - 5);
}

// A row a curator's tool wrote that no drone can fly (a NaN state) is not loaded: Query keeps
// the last good index, and GetPrimitiveStats says why until the row is fixed.
TEST_F(PrimitiveServiceTest, AnUnflyableRowIsReportedInStatsAndNeverServed) {
  const std::string row = std::to_string(ids_[2]);
  test::overwriteStoredStateFloat(path_, ids_[2], 0, std::numeric_limits<float>::quiet_NaN());  // state 0's x
  EXPECT_EQ(gauge("mppi_primitive_index_stale"), 0.0);
  EXPECT_THROW(service_->index().refresh(), std::runtime_error);
  EXPECT_EQ(service_->index().snapshot()->primitives("thesis-sim"), 30u);
  EXPECT_TRUE(waitForGauge("mppi_primitive_index_stale", 1.0));  // for the dashboards
  grpc::ClientContext ctx;
  v1::GetPrimitiveStatsResponse resp;
  ASSERT_TRUE(stub_->GetPrimitiveStats(&ctx, v1::GetPrimitiveStatsRequest{}, &resp).ok());
  EXPECT_NE(resp.index_error().find("primitive " + row + " is not flyable: state 0: not finite"), std::string::npos)
      << resp.index_error();
  {
    SQLite::Database curator(path_, SQLite::OPEN_READWRITE);
    curator.exec("PRAGMA foreign_keys = ON; DELETE FROM primitive WHERE id = " + row);
  }
  service_->index().refresh();
  EXPECT_EQ(service_->index().snapshot()->primitives("thesis-sim"), 29u);
  grpc::ClientContext again;
  v1::GetPrimitiveStatsResponse fixed;
  ASSERT_TRUE(stub_->GetPrimitiveStats(&again, v1::GetPrimitiveStatsRequest{}, &fixed).ok());
  EXPECT_EQ(fixed.index_error(), "");
  EXPECT_TRUE(waitForGauge("mppi_primitive_index_stale", 0.0));
}

// A file moved away while served: every call keeps answering from what was loaded (Stats said
// DATA_LOSS), and index_error says the file is gone.
TEST_F(PrimitiveServiceTest, AFileMovedAwayKeepsAnsweringWithTheIndexErrorSaid) {
  const std::string moved = path_ + ".moved";
  fs::rename(path_, moved);
  EXPECT_THROW(service_->index().refresh(), std::exception);  // what the poller does
  grpc::ClientContext ctx;
  v1::GetPrimitiveStatsResponse resp;
  const grpc::Status st = stub_->GetPrimitiveStats(&ctx, v1::GetPrimitiveStatsRequest{}, &resp);
  fs::rename(moved, path_);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_EQ(resp.models_size(), 1);
  EXPECT_EQ(resp.models(0).primitives(), 30u);
  EXPECT_NE(resp.index_error().find("the file is gone"), std::string::npos) << resp.index_error();
}

// Issue 12, finding 9: a file replaced by `mv` is picked up (another inode: reopened), and a
// file that cannot be read gives DATA_LOSS naming it on Get, List and Stats, while Query keeps
// answering from the last snapshot that loaded.
TEST_F(PrimitiveServiceTest, AReplacedFileIsReopenedAndACorruptOneIsDataLossNotUnimplemented) {
  const std::string replacement = path_ + ".new";
  test::writeSyntheticDatabase(replacement, 4, 7);
  fs::rename(replacement, path_);
  service_->index().refresh();  // what the poller does within 200 ms
  EXPECT_EQ(service_->index().reopens(), 1u);
  EXPECT_EQ(service_->index().snapshot()->primitives("thesis-sim"), 4u);
  {
    grpc::ClientContext ctx;
    v1::GetPrimitiveStatsRequest req;
    v1::GetPrimitiveStatsResponse resp;
    ASSERT_TRUE(stub_->GetPrimitiveStats(&ctx, req, &resp).ok());
    ASSERT_EQ(resp.models_size(), 1);
    EXPECT_EQ(resp.models(0).primitives(), 4u);  // the store reopened with the index
  }

  // A corrupt file moved over it (the header intact, every page after it garbage). In-place
  // damage that SQLite does not read (its page cache) stays unseen, as for any SQLite reader.
  const std::string good = path_ + ".good";
  fs::copy_file(path_, good);
  {
    std::ofstream corrupt(replacement, std::ios::binary);
    std::ifstream original(path_, std::ios::binary);
    std::string header(100, '\0');
    original.read(header.data(), 100);
    corrupt << header << std::string(static_cast<size_t>(fs::file_size(path_)) - 100, '\x5a');
  }
  fs::rename(replacement, path_);
  auto expectDataLoss = [&](const grpc::Status& st, const char* rpc) {
    EXPECT_EQ(st.error_code(), grpc::StatusCode::DATA_LOSS) << rpc << ": " << st.error_message();
    EXPECT_NE(st.error_message().find(path_), std::string::npos) << rpc;
  };
  {
    grpc::ClientContext ctx;
    v1::GetPrimitiveStatsResponse resp;
    expectDataLoss(stub_->GetPrimitiveStats(&ctx, v1::GetPrimitiveStatsRequest{}, &resp), "Stats");
  }
  {
    grpc::ClientContext ctx;
    v1::ListPrimitivesResponse resp;
    expectDataLoss(stub_->ListPrimitives(&ctx, v1::ListPrimitivesRequest{}, &resp), "List");
  }
  {
    grpc::ClientContext ctx;
    v1::GetPrimitiveRequest req;
    req.set_primitive_id(1);
    v1::GetPrimitiveResponse resp;
    expectDataLoss(stub_->GetPrimitive(&ctx, req, &resp), "Get");
  }
  EXPECT_THROW(service_->index().refresh(), std::exception);
  EXPECT_FALSE(service_->index().lastError().empty());
  EXPECT_EQ(service_->index().snapshot()->primitives("thesis-sim"), 4u);  // the last good snapshot
  grpc::ClientContext ctx;
  v1::QueryPrimitiveRequest q;
  q.set_model("thesis-sim");
  set(q.mutable_w1_m(), 0, 0, 0);
  set(q.mutable_w2_m(), 3, 1, 0);
  set(q.mutable_w3_m(), 5, 4, 1);
  v1::QueryPrimitiveResponse qr;
  EXPECT_TRUE(stub_->QueryPrimitive(&ctx, q, &qr).ok());

  fs::rename(good, path_);  // the operator puts a good file back: everything answers again
  service_->index().refresh();
  EXPECT_TRUE(service_->index().lastError().empty());
  grpc::ClientContext again;
  v1::GetPrimitiveStatsResponse resp;
  EXPECT_TRUE(stub_->GetPrimitiveStats(&again, v1::GetPrimitiveStatsRequest{}, &resp).ok());
}

}  // namespace
}  // namespace mppi
