#include "sim_client/fleet_reactors.hpp"

#include <condition_variable>
#include <functional>
#include <mutex>
#include <queue>
#include <random>
#include <thread>
#include <utility>

#include "core/drone_model.hpp"
#include "mppi/v1/control.grpc.pb.h"
#include "proto/wire/wire.hpp"
#include "sim_client/ideal_simulator.hpp"

namespace mppi::sim {
namespace {

using Clock = std::chrono::steady_clock;
constexpr auto kPeriod = std::chrono::microseconds(10000);  // 100 Hz
constexpr long kWarmUpSteps = 50;                           // the first half second is not recorded

class DroneReactor;

/// One thread that sends every drone's next state when it is due.
class Pacer {
 public:
  Pacer() : thread_([this] { run(); }) {}
  ~Pacer() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_one();
    thread_.join();
  }
  Pacer(const Pacer&) = delete;
  Pacer& operator=(const Pacer&) = delete;
  void schedule(DroneReactor* drone, Clock::time_point due);

 private:
  void run();
  using Entry = std::pair<Clock::time_point, DroneReactor*>;
  struct Later {
    bool operator()(const Entry& a, const Entry& b) const { return a.first > b.first; }
  };
  std::mutex mutex_;
  std::condition_variable wake_;
  std::priority_queue<Entry, std::vector<Entry>, Later> due_;
  bool stop_ = false;
  std::thread thread_;  // last: starts once the members above exist
};

/// One drone: its stream as a callback reactor, its simulator, its recorded round trips.
class DroneReactor final : public grpc::ClientBidiReactor<v1::ControlRequest, v1::ControlResponse> {
 public:
  DroneReactor(v1::ControlService::Stub& stub, const FleetDroneOptions& o, Pacer& pacer)
      : pacer_(pacer),
        drone_(core::makeDroneModel(*core::findDronePreset("thesis-sim")), fleetStartState(o.index)),
        steps_(static_cast<long>(o.seconds * 100.0)) {
    std::mt19937 rng(static_cast<unsigned>(o.index));
    next_ = o.start + std::chrono::microseconds(std::uniform_int_distribution<int>(0, 9999)(rng));
    result_.latency_s.reserve(static_cast<size_t>(steps_));
    *out_.mutable_config() = fleetSessionConfig(o);
    stub.async()->Control(&context_, this);
    writing_ = true;
    StartWrite(&out_);
    StartRead(&in_);
    StartCall();
  }

  /// Called by the pacer when the next state is due.
  void sendState() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (done_) return;  // the stream ended while this send was due
    if (writing_) {     // the last write's completion has not run yet: send from OnWriteDone
      send_pending_ = true;
      return;
    }
    writeStateLocked();
  }

  void OnWriteDone(bool ok) override {
    std::lock_guard<std::mutex> lock(mutex_);
    writing_ = false;
    if (!ok) return;
    if (send_pending_) {
      send_pending_ = false;
      writeStateLocked();
    } else if (closing_) {
      StartWritesDone();
    }
  }

  void OnReadDone(bool ok) override {
    if (!ok) return;  // the stream ended: OnDone follows with its status
    if (in_.has_accepted()) {
      pacer_.schedule(this, next_);
    } else if (in_.has_command()) {
      const auto now = Clock::now();
      if (step_ >= kWarmUpSteps) result_.latency_s.push_back(std::chrono::duration<double>(now - sent_).count());
      drone_.step(wire::commandControl(in_.command()), 0.01f);
      if (++step_ < steps_) {
        next_ += kPeriod;
        if (now > next_) next_ = now;  // fell behind: do not burst to catch up
        pacer_.schedule(this, next_);
      } else {
        // The server ends the session with OK; the read below then fails. One write at a time:
        // after the last state's write completes.
        std::lock_guard<std::mutex> lock(mutex_);
        closing_ = true;
        if (!writing_) StartWritesDone();
      }
    }
    StartRead(&in_);
  }

  void OnDone(const grpc::Status& status) override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!status.ok() || step_ < steps_) result_.failed = true;
    if (!status.ok()) result_.error = status.error_message();
    done_ = true;
    finished_.notify_all();
  }

  /// Waits until OnDone ran (cancelling the stream past `deadline`: a command that never came).
  FleetDroneResult finish(Clock::time_point deadline) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!finished_.wait_until(lock, deadline, [this] { return done_; })) {
      context_.TryCancel();
      finished_.wait(lock, [this] { return done_; });
    }
    return std::move(result_);
  }

 private:
  void writeStateLocked() {
    v1::DroneState* s = out_.mutable_state();
    wire::toProto(drone_.state(), s);
    s->set_sequence(static_cast<std::uint64_t>(step_));
    s->set_stamp_ns(step_ * 10000000);
    writing_ = true;
    sent_ = Clock::now();
    StartWrite(&out_);
  }

  Pacer& pacer_;
  grpc::ClientContext context_;
  v1::ControlRequest out_;
  v1::ControlResponse in_;
  IdealSimulator drone_;
  const long steps_;
  long step_ = 0;
  Clock::time_point next_, sent_;
  FleetDroneResult result_;
  std::mutex mutex_;
  std::condition_variable finished_;
  bool writing_ = false, send_pending_ = false, closing_ = false, done_ = false;
};

void Pacer::schedule(DroneReactor* drone, Clock::time_point due) {
  bool earliest = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    earliest = due_.empty() || due < due_.top().first;
    due_.emplace(due, drone);
  }
  if (earliest) wake_.notify_one();
}

void Pacer::run() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stop_) {
    if (due_.empty()) {
      wake_.wait(lock);
      continue;
    }
    const Clock::time_point when = due_.top().first;
    if (Clock::now() < when) {
      wake_.wait_until(lock, when);
      continue;
    }
    DroneReactor* drone = due_.top().second;
    due_.pop();
    lock.unlock();
    drone->sendState();
    lock.lock();
  }
}

}  // namespace

std::vector<FleetDroneResult> flyFleetDronesPaced(const std::vector<std::shared_ptr<grpc::Channel>>& channels,
                                                  const std::vector<int>& indices, const FleetDroneOptions& base) {
  std::vector<std::unique_ptr<v1::ControlService::Stub>> stubs;
  for (const auto& channel : channels) stubs.push_back(v1::ControlService::NewStub(channel));
  std::vector<std::unique_ptr<DroneReactor>> drones;
  Pacer pacer;  // destroyed (its thread joined) before the drones it may still hold entries for
  for (size_t i = 0; i < indices.size(); ++i) {
    FleetDroneOptions o = base;
    o.index = indices[i];
    drones.push_back(std::make_unique<DroneReactor>(*stubs[i % stubs.size()], o, pacer));
  }
  // A drone still flying 30 s after the fleet's end has lost a command (the threaded drone's 2 s
  // receive timeout, with room for a slow start of hundreds of sessions).
  const auto deadline =
      base.start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(base.seconds + 30.0));
  std::vector<FleetDroneResult> results;
  for (auto& d : drones) results.push_back(d->finish(deadline));
  return results;
}

}  // namespace mppi::sim
