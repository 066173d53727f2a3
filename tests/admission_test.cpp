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
  ASSERT_TRUE(a.open("ipv4:10.0.0.1:4000", nullptr, {}, &s1).ok());
  grpc::Status st = a.admitWork(s1, 2000);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(st.error_message().find("max_work_per_session"), std::string::npos);
  EXPECT_DOUBLE_EQ(a.totalWork(), 0);
  ASSERT_TRUE(a.admitWork(s1, 600).ok());
  ASSERT_TRUE(a.open("ipv4:10.0.0.1:4001", nullptr, {}, &s2).ok());  // same host, other port
  ASSERT_TRUE(a.admitWork(s2, 600).ok());
  // A stream counts from its opening, before any config: the per-peer cap refuses the third.
  st = a.open("ipv4:10.0.0.1:4002", nullptr, {}, &s3);
  EXPECT_NE(st.error_message().find("max_sessions_per_peer"), std::string::npos) << st.error_message();
  EXPECT_EQ(s3, 0u);
  ASSERT_TRUE(a.open("ipv4:10.0.0.2:4000", nullptr, {}, &s3).ok());
  st = a.admitWork(s3, 600);
  EXPECT_NE(st.error_message().find("max_total_work"), std::string::npos) << st.error_message();
  ASSERT_TRUE(a.admitWork(s3, 300).ok());
  st = a.open("ipv4:10.0.0.3:4000", nullptr, {}, &s4);
  EXPECT_NE(st.error_message().find("max_sessions:"), std::string::npos) << st.error_message();
  a.release(s1);
  EXPECT_EQ(a.sessions(), 2);
  EXPECT_DOUBLE_EQ(a.totalWork(), 900);
  ASSERT_TRUE(a.open("ipv4:10.0.0.1:4003", nullptr, {}, &s4).ok());
  EXPECT_TRUE(a.admitWork(s4, 600).ok());
}

TEST(Admission, AnIdleStreamIsClosedByItsOwnCallbackOnce) {
  AdmissionLimits limits;
  limits.idle_timeout_s = 5.0;
  Admission a(limits);
  int closes = 0;
  std::uint64_t id = 0;
  ASSERT_TRUE(a.open(
                   "ipv4:10.0.0.1:4000", nullptr,
                   [&] {
                     ++closes;
                     return Admission::IdleReply::kClosed;
                   },
                   &id)
                  .ok());
  const auto now = Admission::Clock::now();
  EXPECT_EQ(a.cancelIdle(now + std::chrono::seconds(1)), 0);
  EXPECT_EQ(a.cancelIdle(now + std::chrono::seconds(10)), 1);
  EXPECT_EQ(a.cancelIdle(now + std::chrono::seconds(20)), 0);  // once
  EXPECT_EQ(closes, 1);
}

TEST(Admission, AStreamWhoseStepIsBeingSolvedIsNotIdle) {
  // A solve longer than the idle timeout (K 4096, N 200: 4-5 s) cancelled the session it served.
  AdmissionLimits limits;
  limits.idle_timeout_s = 2.0;
  Admission a(limits);
  bool solving = true;
  int closes = 0;
  std::uint64_t id = 0;
  ASSERT_TRUE(a.open(
                   "ipv4:10.0.0.1:4000", nullptr,
                   [&] {
                     if (solving) return Admission::IdleReply::kBusy;
                     ++closes;
                     return Admission::IdleReply::kClosed;
                   },
                   &id)
                  .ok());
  const auto now = Admission::Clock::now();
  EXPECT_EQ(a.cancelIdle(now + std::chrono::seconds(3)), 0);  // busy: its clock starts again
  solving = false;
  EXPECT_EQ(a.cancelIdle(now + std::chrono::seconds(4)), 0);  // 1 s since the busy check
  EXPECT_EQ(a.cancelIdle(now + std::chrono::seconds(6)), 1);
  EXPECT_EQ(closes, 1);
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
  /// Waits until the server holds `n` streams: registration (at open) and release (OnDone) run
  /// on the server's threads after what the client sees. 10 s is only a backstop.
  void waitForSessions(int n) const {
    for (int i = 0; i < 1000 && service_->admission().sessions() != n; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }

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
  waitForSessions(0);  // registered as it opened; OnDone releases it after the client saw the status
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
  // No state follows: the server ends the stream (the read ends), whatever the machine's speed,
  // with a status that says why (it was a bare CANCELLED, "Cancelled on the server side").
  EXPECT_FALSE(stream->Read(&r));
  const grpc::Status st = stream->Finish();
  EXPECT_EQ(st.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  EXPECT_NE(st.error_message().find("idle: no message for 0.2 s"), std::string::npos) << st.error_message();
  // The count and OnDone's release follow the cancellation the client already saw.
  for (int i = 0;
       i < 1000 && (service_->admission().sessions() != 0 || counter("mppi_sessions_closed_idle_total") < 1.0); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(counter("mppi_sessions_closed_idle_total"), 1.0);
  EXPECT_EQ(service_->admission().sessions(), 0);
}

TEST_F(AdmissionServiceTest, AStreamThatNeverSendsAConfigCountsAndIsClosedWhenIdle) {
  AdmissionLimits limits;
  limits.idle_timeout_s = 0.2;
  limits.max_sessions_per_peer = 1;
  start(limits);
  auto stub = v1::ControlService::NewStub(channel_);
  grpc::ClientContext silent_ctx;
  silent_ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));  // only a backstop
  auto silent = stub->Control(&silent_ctx);
  // The stream registers as it opens; wait for that (no message is needed for it).
  waitForSessions(1);
  {  // a second stream of the same host is over the per-peer cap at once
    grpc::ClientContext ctx;
    auto second = stub->Control(&ctx);
    v1::ControlResponse r;
    EXPECT_FALSE(second->Read(&r));
    const grpc::Status st = second->Finish();
    if (st.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED) {
      EXPECT_NE(st.error_message().find("max_sessions_per_peer"), std::string::npos) << st.error_message();
    } else {  // the silent stream was closed for idling first (a very slow machine): then it had to be
      EXPECT_EQ(st.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << st.error_message();
    }
  }
  v1::ControlResponse r;
  EXPECT_FALSE(silent->Read(&r));
  const grpc::Status st = silent->Finish();
  EXPECT_EQ(st.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << st.error_message();
  EXPECT_NE(st.error_message().find("idle: no message"), std::string::npos) << st.error_message();
  waitForSessions(0);
  EXPECT_EQ(service_->admission().sessions(), 0);
}

}  // namespace
}  // namespace mppi
