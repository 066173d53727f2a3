// mppi-fleet: a load generator for a running mppi-server (issue 14). D simulated drones at
// 100 Hz over C client connections from P processes, optionally pinned to cores apart from the
// server's, so that the latency measured is the server's and not the load generator's. Prints
// per fleet size the step latency (state sent -> command received: p50, p99, max), the late
// steps, and the server's GPU batches from its /metrics over the same interval.
//   e.g. taskset -c 0-7 mppi-server --listen 127.0.0.1:50051 &
//        mppi-fleet --server 127.0.0.1:50051 --drones 256 1024 --processes 8 --client-cpus 8-15
#include <curl/curl.h>
#include <sched.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "client/control_client.hpp"
#include "sim_client/fleet_drone.hpp"
#include "sim_client/fleet_reactors.hpp"
#include "sim_client/flight_stats.hpp"

namespace {

using namespace mppi;
using Clock = std::chrono::steady_clock;

/// "0-3,8,10-11" -> {0,1,2,3,8,10,11}; throws on anything else.
std::vector<int> parseCpuList(const std::string& text) {
  std::vector<int> cpus;
  std::stringstream in(text);
  std::string part;
  while (std::getline(in, part, ',')) {
    int a = 0, b = 0;
    char dash = 0;
    std::stringstream p(part);
    if (!(p >> a)) throw std::invalid_argument("--client-cpus: '" + part + "' is not a CPU or range");
    b = a;
    if (p >> dash) {
      if (dash != '-' || !(p >> b) || b < a) throw std::invalid_argument("--client-cpus: bad range '" + part + "'");
    }
    for (int c = a; c <= b; ++c) cpus.push_back(c);
  }
  if (cpus.empty()) throw std::invalid_argument("--client-cpus: empty list");
  // A CPU this process may not run on failed only in the children, each saying "cannot pin" and
  // flying unpinned: refused here, before any load.
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  if (sched_getaffinity(0, sizeof allowed, &allowed) == 0)
    for (const int c : cpus)
      if (c < 0 || c >= CPU_SETSIZE || !CPU_ISSET(c, &allowed))
        throw std::invalid_argument("--client-cpus: CPU " + std::to_string(c) + " is not one this process may run on");
  return cpus;
}

size_t appendBody(char* data, size_t size, size_t n, void* out) {
  static_cast<std::string*>(out)->append(data, size * n);
  return size * n;
}

/// The server's /metrics text, or "" when it cannot be read (the table then says so).
std::string scrape(const std::string& url) {
  std::string body;
  CURL* curl = curl_easy_init();
  if (curl == nullptr) return body;
  curl_easy_setopt(curl, CURLOPT_URL, url.c_str());
  curl_easy_setopt(curl, CURLOPT_WRITEFUNCTION, appendBody);
  curl_easy_setopt(curl, CURLOPT_WRITEDATA, &body);
  curl_easy_setopt(curl, CURLOPT_TIMEOUT_MS, 5000L);
  const bool ok = curl_easy_perform(curl) == CURLE_OK;
  curl_easy_cleanup(curl);
  return ok ? body : std::string();
}

/// Sum over label sets of one sample name in Prometheus text (e.g. mppi_gpu_batch_drones_sum).
double metricSum(const std::string& text, const std::string& name) {
  double total = 0.0;
  std::stringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(name, 0) != 0) continue;
    const char next = line.size() > name.size() ? line[name.size()] : '\0';
    if (next != ' ' && next != '{') continue;
    total += std::stod(line.substr(line.rfind(' ') + 1));
  }
  return total;
}

/// Mean of a histogram over the interval between two scrapes, in microseconds ("-" without samples).
std::string meanMicros(const std::string& before, const std::string& after, const std::string& name) {
  const double count = metricSum(after, name + "_count") - metricSum(before, name + "_count");
  if (count <= 0) return "-";
  char text[32];
  std::snprintf(text, sizeof text, "%.1f",
                1e6 * (metricSum(after, name + "_sum") - metricSum(before, name + "_sum")) / count);
  return text;
}

/// One row of the stage table: the server's own account of a step, from its /metrics.
std::string stageRow(int drones, const std::string& before, const std::string& after) {
  std::string row = "| " + std::to_string(drones);
  for (const char* name : {"mppi_executor_queue_seconds", "mppi_solve_duration_seconds", "mppi_gpu_batch_wait_seconds",
                           "mppi_gpu_batch_host_seconds", "mppi_command_write_seconds", "mppi_control_latency_seconds"})
    row += " | " + meanMicros(before, after, name);
  return row + " |";
}

struct ChildResult {
  std::vector<double> latency_s;
  int failed = 0;
  std::map<std::string, int> errors;  ///< the servers' reasons, and how many drones got each
};

/// One load process: its drones as threads over its connections; results into `path`.
[[noreturn]] void runChild(const std::string& server, const std::vector<int>& drones, int connections,
                           const sim::FleetDroneOptions& base, const std::vector<int>& cpus, const std::string& path,
                           pid_t parent) {
  // Ends with its parent: a parent killed mid-fleet left its load processes flying until
  // --seconds ran out (a day of load with --seconds 86400).
  prctl(PR_SET_PDEATHSIG, SIGTERM);
  if (getppid() != parent) std::_Exit(1);  // the parent died before the line above
  if (!cpus.empty()) {
    cpu_set_t set;
    CPU_ZERO(&set);
    for (int c : cpus) CPU_SET(c, &set);
    if (sched_setaffinity(0, sizeof set, &set) != 0) std::fprintf(stderr, "mppi-fleet: cannot pin to --client-cpus\n");
  }
  std::vector<std::shared_ptr<grpc::Channel>> channels;
  for (int c = 0; c < std::max(1, connections); ++c) channels.push_back(client::connect(server, true));
  const std::vector<sim::FleetDroneResult> results = sim::flyFleetDronesPaced(channels, drones, base);
  std::ofstream out(path, std::ios::binary);
  for (const auto& r : results) {
    const int failed = r.failed ? 1 : 0;
    const long n = static_cast<long>(r.latency_s.size());
    out.write(reinterpret_cast<const char*>(&failed), sizeof failed);
    out.write(reinterpret_cast<const char*>(&n), sizeof n);
    out.write(reinterpret_cast<const char*>(r.latency_s.data()), static_cast<std::streamsize>(sizeof(double) * n));
    const long chars = static_cast<long>(r.error.size());
    out.write(reinterpret_cast<const char*>(&chars), sizeof chars);
    out.write(r.error.data(), static_cast<std::streamsize>(chars));
  }
  out.close();  // _Exit runs no destructors: flush the file here
  std::_Exit(out ? 0 : 1);
}

ChildResult readChild(const std::string& path) {
  ChildResult r;
  std::ifstream in(path, std::ios::binary);
  int failed = 0;
  long n = 0;
  while (in.read(reinterpret_cast<char*>(&failed), sizeof failed) && in.read(reinterpret_cast<char*>(&n), sizeof n)) {
    r.failed += failed;
    const size_t at = r.latency_s.size();
    r.latency_s.resize(at + static_cast<size_t>(n));
    in.read(reinterpret_cast<char*>(r.latency_s.data() + at), static_cast<std::streamsize>(sizeof(double) * n));
    long chars = 0;
    if (!in.read(reinterpret_cast<char*>(&chars), sizeof chars) || chars < 0 || chars > 65536) break;
    std::string error(static_cast<size_t>(chars), '\0');
    in.read(error.data(), chars);
    if (!error.empty()) ++r.errors[error];
  }
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "mppi-fleet: D simulated drones at 100 Hz against a running mppi-server, from P processes over C connections;\n"
      "step latency (state sent -> command received) and late steps per fleet size, the server's GPU batches from "
      "its /metrics"};
  std::string server = "127.0.0.1:50051", metrics_url = "http://127.0.0.1:9464/metrics", cpu_text, backend;
  std::vector<int> fleets{64};
  int connections = 64, processes = 4;
  sim::FleetDroneOptions base;
  double late_ms = 10.0;
  app.add_option("--server", server, "mppi-server address (a name resolving to several balances over them)")
      ->capture_default_str();
  app.add_option("--drones", fleets, "fleet sizes, flown one after the other")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  app.add_option("--connections", connections,
                 "client TCP connections in all, spread over the processes (at least one each: raised to --processes)")
      ->capture_default_str()
      ->check(CLI::Range(1, 65536));
  app.add_option("--processes", processes, "load processes, the drones spread over them")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  app.add_option("--client-cpus", cpu_text,
                 "pin the load processes to these CPUs (e.g. 8-15), apart from the server's");
  app.add_option("--seconds", base.seconds, "flight time per fleet [s]; its first 0.5 s warm up and are not measured")
      ->capture_default_str()
      ->check(CLI::Range(0.6, 86400.0));
  app.add_option("--rollouts", base.rollouts, "K per drone")->capture_default_str()->check(CLI::Range(1, 65536));
  app.add_option("--horizon", base.horizon, "N per drone")->capture_default_str()->check(CLI::Range(1, 200));
  app.add_option("--backend", backend, "session backend (empty: the server's default)");
  app.add_option("--metrics", metrics_url, "the server's /metrics URL (empty: do not read it)")->capture_default_str();
  app.add_option("--late-ms", late_ms, "a step slower than this is late [ms]")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 1e6));
  CLI11_PARSE(app, argc, argv);
  const double late_s = late_ms * 1e-3;

  std::vector<int> cpus;
  try {
    if (!cpu_text.empty()) cpus = parseCpuList(cpu_text);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mppi-fleet: %s\n", e.what());
    return 2;
  }
  base.backend = backend;
  // One check before the load: a wrong address is one clear line, not D failed drones. It runs
  // in a child of its own, as every gRPC call here does: gRPC's threads do not survive a fork,
  // and a parent that had called it would hand broken state to the load processes.
  std::fflush(nullptr);
  const pid_t probe = fork();
  if (probe == 0) {
    v1::GetCapabilitiesResponse caps;
    const grpc::Status s = client::getCapabilities(*client::connect(server), &caps, std::chrono::milliseconds(5000));
    if (!s.ok()) {
      std::fprintf(stderr, "mppi-fleet: %s: %s\n", server.c_str(), s.error_message().c_str());
      std::_Exit(1);
    }
    std::printf(
        "server %s (%s, %s backend, device: %s), K=%d N=%d, %.1f s per fleet, %d processes%s%s, late > %.1f ms\n\n",
        server.c_str(), caps.server_version().c_str(), caps.default_backend().c_str(),
        caps.device().empty() ? "none" : caps.device().c_str(), base.rollouts, base.horizon, base.seconds, processes,
        cpus.empty() ? "" : ", pinned to CPUs ", cpu_text.c_str(), late_s * 1e3);
    std::fflush(stdout);
    std::_Exit(0);
  }
  int probe_status = 1;
  if (probe < 0 || waitpid(probe, &probe_status, 0) != probe || !WIFEXITED(probe_status) ||
      WEXITSTATUS(probe_status) != 0)
    return 1;
  curl_global_init(CURL_GLOBAL_DEFAULT);
  const auto dir = std::filesystem::temp_directory_path() / ("mppi-fleet-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  std::printf(
      "| drones | connections | processes | steps | p50 [us] | p99 [us] | max [us] | late | > 2 ms | failed | "
      "server batches/s | mean batch [drones] |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | "
      "--- | --- |\n");
  int status_code = 0;
  std::vector<std::string> stages;
  for (const int d : fleets) {
    const int procs = std::min(processes, d);
    const int conns = std::max(procs, std::min(connections, d));
    const std::string before = metrics_url.empty() ? "" : scrape(metrics_url);
    const auto t0 = Clock::now();
    // Every process starts its drones at the same instant (CLOCK_MONOTONIC is machine-wide),
    // late enough for every session to open first.
    base.start = Clock::now() + std::chrono::milliseconds(500 + 3 * d);
    std::fflush(nullptr);
    std::vector<pid_t> children;
    std::vector<std::string> files;
    const pid_t parent = getpid();
    for (int p = 0; p < procs; ++p) {
      std::vector<int> mine;
      for (int i = p; i < d; i += procs) mine.push_back(i);
      files.push_back((dir / ("child-" + std::to_string(p) + ".bin")).string());
      const int my_conns = conns / procs + (p < conns % procs ? 1 : 0);
      const pid_t pid = fork();
      if (pid < 0) {
        std::perror("mppi-fleet: fork");
        return 1;
      }
      if (pid == 0) runChild(server, mine, my_conns, base, cpus, files.back(), parent);
      children.push_back(pid);
    }
    int crashed = 0;
    for (pid_t pid : children) {
      int st = 0;
      waitpid(pid, &st, 0);
      if (!(WIFEXITED(st) && WEXITSTATUS(st) == 0)) ++crashed;
    }
    const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
    const std::string after = metrics_url.empty() ? "" : scrape(metrics_url);
    std::vector<double> all;
    int failed = crashed;
    std::map<std::string, int> errors;
    for (const auto& f : files) {
      ChildResult r = readChild(f);
      failed += r.failed;
      for (const auto& [error, count] : r.errors) errors[error] += count;
      all.insert(all.end(), r.latency_s.begin(), r.latency_s.end());
      std::filesystem::remove(f);
    }
    // The servers' reasons (RESOURCE_EXHAUSTED, an unknown backend): the table alone said "failed".
    for (const auto& [error, count] : errors)
      std::fprintf(stderr, "mppi-fleet: %d of %d drones failed: %s\n", count, d, error.c_str());
    char batch[64] = "-", rate[64] = "-";
    if (!before.empty() && !after.empty()) {
      const double count =
          metricSum(after, "mppi_gpu_batch_drones_count") - metricSum(before, "mppi_gpu_batch_drones_count");
      const double sum = metricSum(after, "mppi_gpu_batch_drones_sum") - metricSum(before, "mppi_gpu_batch_drones_sum");
      std::snprintf(rate, sizeof rate, "%.0f", count / wall);
      if (count > 0) std::snprintf(batch, sizeof batch, "%.2f", sum / count);
    }
    if (!before.empty() && !after.empty()) stages.push_back(stageRow(d, before, after));
    std::printf("| %d | %d | %d | %zu | %.0f | %.0f | %.0f | %ld | %ld | %d | %s | %s |\n", d, conns, procs, all.size(),
                1e6 * sim::percentile(all, 50), 1e6 * sim::percentile(all, 99), 1e6 * sim::percentile(all, 100),
                sim::stepsOver(all, late_s), sim::stepsOver(all, 0.002), failed, rate, batch);
    std::fflush(stdout);
    if (failed) status_code = 1;
  }
  if (!stages.empty()) {
    std::printf(
        "\nWhere the server's time goes, means over each fleet [us] (docs/fleet.md): executor queue = state read -> "
        "solve starts; solve = the iteration, of which batch wait = submitted -> batch starts; batch host = one "
        "batch's wall time on its leader; write = StartWrite -> written; server latency = state read -> written.\n"
        "| drones | executor queue | solve | batch wait | batch host | write | server latency |\n"
        "| --- | --- | --- | --- | --- | --- | --- |\n");
    for (const auto& row : stages) std::printf("%s\n", row.c_str());
  }
  std::filesystem::remove_all(dir);
  curl_global_cleanup();
  return status_code;
}
