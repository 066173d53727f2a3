// A fleet of drones on one server: D clients, each a thread with its own control stream, step
// at 100 Hz (random phase) in lockstep with an ideal simulator; prints median / p99 of the
// end-to-end step (state sent -> command received, gRPC on loopback) per fleet size, and the
// batch sizes the GPU saw. The drones share --connections TCP connections (one each, up to 64).
// --abusive A adds A sessions of the largest admitted work stepping back to back (no pacing),
// to show what they cost the paced fleet; a long --seconds is the soak (issue 12): the process's
// RSS and open descriptors are sampled during the flight and their growth printed.
#include <grpcpp/grpcpp.h>

#include <unistd.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <random>
#include <string>
#include <thread>

#include "client/control_client.hpp"
#include "proto/wire/wire.hpp"
#include "server/service/backend_registry.hpp"
#include "server/service/control_service.hpp"
#include "sim_client/fleet_drone.hpp"
#include "sim_client/fleet_reactors.hpp"
#include "sim_client/flight_stats.hpp"
#include "tests/support/loopback_server.hpp"

namespace {

using namespace mppi;
using Clock = std::chrono::steady_clock;

struct FleetResult {
  std::vector<double> latency_s;  ///< state sent -> command received, per recorded step
};

/// One drone on a thread of its own (sim::flyFleetDrone: the abusive, unpaced ones), its steps added to `out`.
void flyDrone(const std::shared_ptr<grpc::Channel>& channel, int index, int rollouts, int horizon, double seconds,
              bool paced, Clock::time_point start, FleetResult* out, std::mutex* mutex, std::atomic<int>* failures) {
  sim::FleetDroneOptions options;
  options.index = index;
  options.rollouts = rollouts;
  options.horizon = horizon;
  options.seconds = seconds;
  options.paced = paced;
  options.start = start;
  const sim::FleetDroneResult r = sim::flyFleetDrone(channel, options);
  if (r.failed) failures->fetch_add(1);
  std::lock_guard<std::mutex> lock(*mutex);
  out->latency_s.insert(out->latency_s.end(), r.latency_s.begin(), r.latency_s.end());
}

/// Resident set size of this process (server and clients: one process) [MB].
double residentMegabytes() {
  std::ifstream statm("/proc/self/statm");
  long pages = 0, resident = 0;
  statm >> pages >> resident;
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / 1e6;
}

int openDescriptors() {
  std::error_code error;
  int n = 0;
  for (auto it = std::filesystem::directory_iterator("/proc/self/fd", error);
       !error && it != std::filesystem::directory_iterator(); it.increment(error))
    ++n;
  return n;
}

/// Samples RSS and descriptors every `every_s` until stopped; the first sample after `warm_s`
/// is the baseline the growth is measured from (start-up allocations are not growth).
class ResourceSampler {
 public:
  ResourceSampler(double warm_s, double every_s) : thread_([this, warm_s, every_s] { run(warm_s, every_s); }) {}
  ~ResourceSampler() { stop(); }
  void stop() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stopping_ = true;
    }
    wake_.notify_all();
    if (thread_.joinable()) thread_.join();
  }
  double rssFirst() const { return rss_.empty() ? 0.0 : rss_.front(); }
  double rssLast() const { return rss_.empty() ? 0.0 : rss_.back(); }
  double rssMax() const { return rss_.empty() ? 0.0 : *std::max_element(rss_.begin(), rss_.end()); }
  int fdsFirst() const { return fds_.empty() ? 0 : fds_.front(); }
  int fdsLast() const { return fds_.empty() ? 0 : fds_.back(); }

 private:
  void run(double warm_s, double every_s) {
    std::unique_lock<std::mutex> lock(mutex_);
    auto next = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(warm_s));
    while (!wake_.wait_until(lock, next, [this] { return stopping_; })) {
      rss_.push_back(residentMegabytes());
      fds_.push_back(openDescriptors());
      next += std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(every_s));
    }
  }

  std::mutex mutex_;
  std::condition_variable wake_;
  bool stopping_ = false;
  std::vector<double> rss_;
  std::vector<int> fds_;
  std::thread thread_;  ///< last: starts after the members it uses
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"fleet_bench: end-to-end step latency of D drones at 100 Hz on one server"};
  std::vector<int> fleets{1, 8, 32, 64, 128, 256, 1024};
  int rollouts = 512, horizon = 20, threads = static_cast<int>(std::thread::hardware_concurrency());
  int connections = 64;
  double seconds = 3.0;
  std::string backend = "cuda";
  int abusive = 0, abusive_rollouts = 65536, abusive_horizon = 64;
  double sample_s = 10.0;
  app.add_option("--drones", fleets, "fleet sizes");
  app.add_option("--rollouts", rollouts, "K per drone")->capture_default_str();
  app.add_option("--horizon", horizon, "N per drone")->capture_default_str();
  app.add_option("--seconds", seconds, "flight time per fleet")->capture_default_str();
  app.add_option("--backend", backend, "cuda or cpu")->capture_default_str();
  app.add_option("--threads", threads, "CPU rollout threads")->capture_default_str();
  app.add_option("--connections", connections,
                 "client TCP connections to the server, drones spread over them (1: every stream on one)")
      ->capture_default_str()
      ->check(CLI::Range(1, 4096));
  app.add_option("--abusive", abusive, "extra sessions stepping back to back with the work below")
      ->capture_default_str()
      ->check(CLI::Range(0, 64));
  app.add_option("--abusive-rollouts", abusive_rollouts, "K of each abusive session")->capture_default_str();
  app.add_option("--abusive-horizon", abusive_horizon,
                 "N of each abusive session (the default K x N is the server's default work cap per session)")
      ->capture_default_str();
  app.add_option("--sample-s", sample_s,
                 "RSS and descriptor sampling interval [s] (the first sample after 10 % of the flight)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);

  std::atomic<long> batches{0}, batched_drones{0};
  std::atomic<double> gpu_time{0.0};
  ThreadPool pool(threads);
  ThreadPool bulk_pool(threads, true);  // as mppi-server runs bulk sessions
  service::BackendRegistry backends(pool, backend, [&](int /*gpu*/, const BatchTiming& t) {
    batches.fetch_add(1);
    batched_drones.fetch_add(t.drones);
    gpu_time.store(gpu_time.load() + t.gpu_s);
  });
  backends.setBulkPool(&bulk_pool);
  if (backends.resolve(backend).empty()) {
    std::fprintf(stderr, "fleet_bench: backend %s unavailable: %s\n", backend.c_str(),
                 backends.deviceDescription().c_str());
    return 1;
  }
  std::printf("backend %s, device: %s, K=%d N=%d, %.1f s per fleet, up to %d client connections", backend.c_str(),
              backends.deviceDescription().c_str(), rollouts, horizon, seconds, connections);
  if (abusive)
    std::printf(", beside %d abusive sessions K=%d N=%d stepping back to back", abusive, abusive_rollouts,
                abusive_horizon);
  std::printf(
      "\nRSS and descriptors: the whole process (server and clients), first sample after 10 %% of the flight\n\n");
  std::printf(
      "| drones | steps | median [us] | p99 [us] | max [us] | late (>10 ms) | > 2 ms | mean batch | GPU time per batch "
      "[us] "
      "| RSS first -> last (max) [MB] | RSS growth | fds first -> last |\n");
  std::printf("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
  std::vector<std::string> abusive_rows;
  for (int d : fleets) {
    ThreadPool executor(d + 8);
    service::ServiceMetrics metrics("bench");
    service::ServiceOptions options;
    ThreadPool bulk_executor(abusive + 4, true);
    service::ControlService service(options, backends, executor, metrics);
    service.setBulkExecutor(&bulk_executor);
    test::LoopbackServer server(&service);
    std::vector<std::shared_ptr<grpc::Channel>> channels;
    for (int c = 0; c < std::min(connections, d); ++c) channels.push_back(client::connect(server.address(), true));
    FleetResult result, abusive_result;
    std::mutex mutex;
    std::atomic<int> failures{0};
    batches = 0;
    batched_drones = 0;
    gpu_time = 0.0;
    const auto start = Clock::now() + std::chrono::milliseconds(200 + 2 * d);  // all sessions open first
    std::vector<std::thread> drones;
    ResourceSampler resources(std::max(1.0, 0.1 * seconds), sample_s);
    // The paced fleet as callback reactors on one pacer thread (sim::flyFleetDronesPaced): a
    // thread per drone made the clients, not the server, set the latency (docs/fleet.md).
    drones.emplace_back([&, d] {
      sim::FleetDroneOptions base;
      base.rollouts = rollouts;
      base.horizon = horizon;
      base.seconds = seconds;
      base.start = start;
      std::vector<int> indices(static_cast<size_t>(d));
      for (int i = 0; i < d; ++i) indices[static_cast<size_t>(i)] = i;
      for (const auto& r : sim::flyFleetDronesPaced(channels, indices, base)) {
        if (r.failed) failures.fetch_add(1);
        std::lock_guard<std::mutex> lock(mutex);
        result.latency_s.insert(result.latency_s.end(), r.latency_s.begin(), r.latency_s.end());
      }
    });
    std::atomic<int> abusive_failures{0};
    for (int i = 0; i < abusive; ++i) {  // their own connection each, as separate clients would have
      auto channel = client::connect(server.address(), true);
      drones.emplace_back(flyDrone, channel, d + i, abusive_rollouts, abusive_horizon, seconds, false, start,
                          &abusive_result, &mutex, &abusive_failures);
    }
    for (auto& t : drones) t.join();
    resources.stop();  // its last sample was taken in flight: sessions closing free memory
    const auto count = [](long n) { return std::to_string(n); };
    const long b = batches.load();
    std::printf(
        "| %d | %zu | %.0f | %.0f | %.0f | %ld | %ld | %.1f | %.0f | %.0f -> %.0f (%.0f) | %+.1f %% | %d -> %d |%s\n",
        d, result.latency_s.size(), 1e6 * sim::percentile(result.latency_s, 50),
        1e6 * sim::percentile(result.latency_s, 99), 1e6 * sim::percentile(result.latency_s, 100),
        sim::stepsOver(result.latency_s, 0.01), sim::stepsOver(result.latency_s, 0.002),
        b ? static_cast<double>(batched_drones.load()) / static_cast<double>(b) : 0.0,
        b ? 1e6 * gpu_time.load() / static_cast<double>(b) : 0.0, resources.rssFirst(), resources.rssLast(),
        resources.rssMax(), resources.rssFirst() > 0 ? 100.0 * (resources.rssLast() / resources.rssFirst() - 1.0) : 0.0,
        resources.fdsFirst(), resources.fdsLast(),
        failures.load() ? (" " + count(failures.load()) + " drones failed").c_str() : "");
    if (abusive)
      abusive_rows.push_back("| " + count(d) + " | " + count(static_cast<long>(abusive_result.latency_s.size())) +
                             " | " + count(std::lround(1e3 * sim::percentile(abusive_result.latency_s, 50))) + " | " +
                             count(std::lround(1e3 * sim::percentile(abusive_result.latency_s, 100))) + " | " +
                             count(abusive_failures.load()) + " |");
    std::fflush(stdout);
  }
  if (!abusive_rows.empty()) {
    std::printf(
        "\nabusive sessions (unpaced, beside the fleet above)\n\n| fleet | their steps | median [ms] | max [ms] | "
        "failed |\n"
        "| --- | --- | --- | --- | --- |\n");
    for (const auto& row : abusive_rows) std::printf("%s\n", row.c_str());
  }
  return 0;
}
