// Admission and idle sessions (issue 12, findings 2 and 4): caps refuse with RESOURCE_EXHAUSTED
// naming the limit, a released session frees its share, a silent session is closed and counted.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <thread>

#include "server/service/admission.hpp"
#include "tests/support/control_service_harness.hpp"

namespace mppi {
namespace {

using service::Admission;
using service::AdmissionLimits;

TEST(Admission, EachCapRefusesNamingItselfAndAReleaseFreesItsShare) {
  AdmissionLimits limits;
  limits.max_sessions = 3;
  limits.max_sessions_per_peer = 2;
  limits.max_work_per_session = 1000;
  limits.max_total_work = 1500;
  Admission a(limits);
  std::uint64_t s1 = 0, s2 = 0, s3 = 0, s4 = 0;
  grpc::Status st = a.admit("ipv4:10.0.0.1:4000", 2000, nullptr, &s1);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(st.error_message().find("max_work_per_session"), std::string::npos);
  EXPECT_EQ(s1, 0u);
  ASSERT_TRUE(a.admit("ipv4:10.0.0.1:4000", 600, nullptr, &s1).ok());
  ASSERT_TRUE(a.admit("ipv4:10.0.0.1:4001", 600, nullptr, &s2).ok());  // same host, other port
  st = a.admit("ipv4:10.0.0.1:4002", 100, nullptr, &s3);
  EXPECT_NE(st.error_message().find("max_sessions_per_peer"), std::string::npos) << st.error_message();
  st = a.admit("ipv4:10.0.0.2:4000", 600, nullptr, &s3);
  EXPECT_NE(st.error_message().find("max_total_work"), std::string::npos) << st.error_message();
  ASSERT_TRUE(a.admit("ipv4:10.0.0.2:4000", 300, nullptr, &s3).ok());
  st = a.admit("ipv4:10.0.0.3:4000", 1, nullptr, &s4);
  EXPECT_NE(st.error_message().find("max_sessions:"), std::string::npos) << st.error_message();
  a.release(s1);
  EXPECT_EQ(a.sessions(), 2);
  EXPECT_DOUBLE_EQ(a.totalWork(), 900);
  EXPECT_TRUE(a.admit("ipv4:10.0.0.1:4003", 600, nullptr, &s4).ok());
}

TEST(Admission, PeerHostDropsThePort) {
  EXPECT_EQ(service::peerHost("ipv4:10.0.0.2:51234"), "ipv4:10.0.0.2");
  EXPECT_EQ(service::peerHost("ipv6:[::1]:5"), "ipv6:[::1]");
  EXPECT_EQ(service::peerHost("unix:/tmp/s"), "unix:/tmp/s");
  EXPECT_DOUBLE_EQ(service::sessionWork(512, 40, 3), 512.0 * 40.0 * 4.0);
}

class AdmissionServiceTest : public ::testing::Test {
 protected:
  void start(AdmissionLimits limits) {
    service::ServiceOptions options;
    options.admission = limits;
    harness_ = std::make_unique<test::ControlServiceHarness>(options);
    service_ = &harness_->service;
    channel_ = harness_->channel;
  }
  static v1::ControlRequest config(int rollouts, int horizon) {
    v1::ControlRequest req;
    auto* c = req.mutable_config();
    c->set_preset("thesis-sim");
    c->mutable_settings()->set_rollouts(rollouts);
    c->mutable_settings()->set_horizon_steps(horizon);
    auto* w = c->add_waypoints_m();
    w->set_x(1.0);
    w->set_z(2.0);
    return req;
  }
  double counter(const std::string& name) const { return harness_->metricSum(name); }

  std::unique_ptr<test::ControlServiceHarness> harness_;
  service::ControlService* service_ = nullptr;
  std::shared_ptr<grpc::Channel> channel_;
};

TEST_F(AdmissionServiceTest, ASessionOverTheWorkCapIsResourceExhaustedAndCounted) {
  start(AdmissionLimits{});  // defaults: K * N <= 2^22
  auto stub = v1::ControlService::NewStub(channel_);
  grpc::ClientContext ctx;
  auto stream = stub->Control(&ctx);
  ASSERT_TRUE(stream->Write(config(65536, 200)));
  v1::ControlResponse r;
  EXPECT_FALSE(stream->Read(&r));
  const grpc::Status st = stream->Finish();
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(st.error_message().find("max_work_per_session"), std::string::npos) << st.error_message();
  EXPECT_EQ(service_->admission().sessions(), 0);
}

TEST_F(AdmissionServiceTest, ASilentSessionIsClosedAfterTheIdleTimeoutAndCounted) {
  AdmissionLimits limits;
  limits.idle_timeout_s = 0.2;
  start(limits);
  auto stub = v1::ControlService::NewStub(channel_);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));  // only a backstop
  auto stream = stub->Control(&ctx);
  ASSERT_TRUE(stream->Write(config(64, 10)));
  v1::ControlResponse r;
  ASSERT_TRUE(stream->Read(&r));
  ASSERT_TRUE(r.has_accepted());
  EXPECT_EQ(service_->admission().sessions(), 1);
  // No state follows: the server cancels the stream (the read ends), whatever the machine's speed.
  EXPECT_FALSE(stream->Read(&r));
  EXPECT_EQ(stream->Finish().error_code(), grpc::StatusCode::CANCELLED);
  // The count and OnDone's release follow the cancellation the client already saw.
  for (int i = 0;
       i < 1000 && (service_->admission().sessions() != 0 || counter("mppi_sessions_closed_idle_total") < 1.0); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(counter("mppi_sessions_closed_idle_total"), 1.0);
  EXPECT_EQ(service_->admission().sessions(), 0);
}

}  // namespace
}  // namespace mppi
