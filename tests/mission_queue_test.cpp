// service::MissionQueue: a full queue first drops the missions whose callers left (a fuzzer
// finding: requests sent and then cancelled kept everyone else out until their turns came). Its
// own test executable: the seeding helper is forked, which is only safe while the process has
// one thread. No mission here is solved; the worker is held inside the first one's cancel check.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <future>
#include <memory>

#include "core/drone_model.hpp"
#include "db/primitive_store.hpp"
#include "db/seeding_process.hpp"
#include "server/service/mission_queue.hpp"

namespace mppi {
namespace {

namespace fs = std::filesystem;
using Failure = service::MissionResult::Failure;

TEST(MissionQueue, AFullQueueDropsTheMissionsWhoseCallersLeftBeforeRefusingANewOne) {
  const std::string path = (fs::temp_directory_path() / ("mppi-queue-" + std::to_string(::getpid()) + ".db")).string();
  fs::remove(path);
  {
    db::PrimitiveStore store(path, db::OpenMode::kCreate);
    store.putModel(*core::findDronePreset("thesis-sim"), db::BinParams{});
  }
  db::SeedingProcess solver(path);  // forked before any thread starts
  db::LivePrimitiveIndex index(path);
  {
    service::MissionQueue queue(solver, index, /*max_waiting=*/2);
    core::Track track;
    track.start = {0, 0, 5};
    track.waypoints = {{4, 0, 5}, {7, 3, 5}, {5, 7, 6}};

    // The first mission holds the worker in its cancel check until the test lets it go.
    std::promise<void> worker_inside, release;
    std::shared_future<void> released = release.get_future().share();
    std::promise<Failure> first;
    ASSERT_TRUE(queue.submit(
        track, {}, [&](const service::MissionResult& r) { first.set_value(r.failure); },
        [&] {
          worker_inside.set_value();
          released.wait();
          return true;
        }));
    worker_inside.get_future().wait();

    // Two wait, and their callers leave; the queue is full.
    std::atomic<bool> left{false};
    std::promise<Failure> a, b;
    ASSERT_TRUE(queue.submit(
        track, {}, [&](const service::MissionResult& r) { a.set_value(r.failure); }, [&] { return left.load(); }));
    ASSERT_TRUE(queue.submit(
        track, {}, [&](const service::MissionResult& r) { b.set_value(r.failure); }, [&] { return left.load(); }));
    std::atomic<int> refused_calls{0};
    EXPECT_FALSE(queue.submit(
        track, {}, [&](const service::MissionResult&) { ++refused_calls; }, [] { return false; }))
        << "two callers still wait: the queue is full";
    left = true;
    // Now the full queue answers the two that left and takes the new mission.
    std::promise<Failure> c;
    EXPECT_TRUE(queue.submit(
        track, {}, [&](const service::MissionResult& r) { c.set_value(r.failure); }, [] { return true; }));
    EXPECT_EQ(a.get_future().get(), Failure::kCancelled);
    EXPECT_EQ(b.get_future().get(), Failure::kCancelled);
    release.set_value();
    EXPECT_EQ(first.get_future().get(), Failure::kCancelled);
    EXPECT_EQ(c.get_future().get(), Failure::kCancelled);  // its caller left too, when its turn came
    EXPECT_EQ(refused_calls.load(), 0) << "a refused mission is never answered";
  }
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(path + suffix);
}

TEST(MissionQueue, ACallerWhoLeavesDuringTheSolveStopsIt) {
  // An explicit cancel has no deadline to budget by: the solve went on for minutes.
  const std::string path =
      (fs::temp_directory_path() / ("mppi-queue-cancel-" + std::to_string(::getpid()) + ".db")).string();
  fs::remove(path);
  {
    db::PrimitiveStore store(path, db::OpenMode::kCreate);
    store.putModel(*core::findDronePreset("thesis-sim"), db::BinParams{});
  }
  db::SeedingProcess solver(path);  // forked before any thread starts
  db::LivePrimitiveIndex index(path);
  {
    service::MissionQueue queue(solver, index);
    core::Track track;
    track.name = "long";
    track.start = {0, 0, 5};
    for (int i = 0; i < 30; ++i)
      track.waypoints.push_back({4.0f * static_cast<float>(i + 1), i % 2 ? 3.0f : 0.0f, 5.0f});
    std::atomic<int> asked{0};
    std::promise<service::MissionResult> done;
    ASSERT_TRUE(queue.submit(
        track, {}, [&](const service::MissionResult& r) { done.set_value(r); },
        [&] { return ++asked > 1; }));  // there at its turn, gone right after
    const service::MissionResult r = done.get_future().get();
    EXPECT_EQ(r.failure, Failure::kCancelled) << r.message;
    EXPECT_NE(r.message.find("during the solve"), std::string::npos) << r.message;
    EXPECT_TRUE(r.outcomes.empty());  // not solved to its end: no outcome came back
  }
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(path + suffix);
}

}  // namespace
}  // namespace mppi
