// The primitive database with 1000 primitives: import rate, file size per primitive, and the
// query latency of Alg. 6 in process and over gRPC on loopback (p50 / p99).
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <random>

#include "client/control_client.hpp"
#include "proto/wire/wire.hpp"
#include "client/latency_stats.hpp"
#include "mppi/v1/primitives.grpc.pb.h"
#include "tests/support/loopback_server.hpp"
#include "server/service/primitive_service.hpp"
#include "tests/support/synthetic_primitives.hpp"

int main(int argc, char** argv) {
  using namespace mppi;
  using Clock = std::chrono::steady_clock;
  CLI::App app{"db_bench: primitive database import, size and query latency"};
  int primitives = 1000, queries = 20000;
  std::string path = (std::filesystem::temp_directory_path() / ("mppi-db-bench-" + std::to_string(::getpid()) + ".db")).string();
  app.add_option("--primitives", primitives, "primitives to import")->capture_default_str();
  app.add_option("--queries", queries, "queries per measurement")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  std::filesystem::remove(path);

  const auto model = core::makeDroneModel(*core::findDronePreset("thesis-sim"));
  std::mt19937 rng(1);
  std::vector<db::RawPrimitive> raws;
  for (int i = 0; i < primitives; ++i) raws.push_back(test::syntheticPrimitive(test::randomTrack(rng), model, "thesis-sim"));
  long states = 0;
  double import_s = 0.0;
  {
    db::PrimitiveStore store(path, db::OpenMode::kCreate);
    store.putModel(*core::findDronePreset("thesis-sim"), db::BinParams{});
    const auto t0 = Clock::now();
    store.importAll(std::move(raws), 0.01f);
    import_s = std::chrono::duration<double>(Clock::now() - t0).count();
    states = store.stats("thesis-sim").states;
    store.database().exec("PRAGMA wal_checkpoint(TRUNCATE)");
  }
  const double bytes = static_cast<double>(std::filesystem::file_size(path));

  service::PrimitiveService service(path, nullptr);
  const auto index = service.index().snapshot();
  std::vector<std::array<core::Vec3, 4>> triplets;
  for (int i = 0; i < queries; ++i) triplets.push_back(test::randomTrack(rng));
  std::vector<double> local;
  int fallbacks = 0, neighbours = 0;
  for (const auto& t : triplets) {
    const auto t0 = Clock::now();
    const auto r = index->query("thesis-sim", t[1], t[2], t[3]);
    local.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    fallbacks += r.source == db::QuerySource::kLinearInterpolation;
    neighbours += r.source == db::QuerySource::kNeighbourBin;
  }

  test::LoopbackServer server(&service);
  auto stub = v1::PrimitiveService::NewStub(client::connect(server.address()));
  std::vector<double> remote;
  for (int i = 0; i < std::min(queries, 5000); ++i) {
    const auto& t = triplets[static_cast<size_t>(i)];
    v1::QueryPrimitiveRequest req;
    req.set_model("thesis-sim");
    wire::toProto(t[1], req.mutable_w1_m());
    wire::toProto(t[2], req.mutable_w2_m());
    wire::toProto(t[3], req.mutable_w3_m());
    grpc::ClientContext ctx;
    v1::QueryPrimitiveResponse resp;
    const auto t0 = Clock::now();
    if (!stub->QueryPrimitive(&ctx, req, &resp).ok()) return 1;
    if (i >= 100) remote.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
  }

  std::printf("| %d primitives, %.0f states each on average | value |\n| --- | --- |\n", primitives,
              static_cast<double>(states) / primitives);
  std::printf("| import rate | %.0f primitives/s (%.2f s) |\n", primitives / import_s, import_s);
  std::printf("| file size per primitive | %.1f KB (%.1f MB total) |\n", bytes / primitives / 1024.0, bytes / 1048576.0);
  std::printf("| query in process p50 / p99 | %.1f / %.1f us (of %d: %d from a neighbouring bin, %d linear interpolation) |\n",
              1e6 * client::percentile(local, 50), 1e6 * client::percentile(local, 99), queries, neighbours, fallbacks);
  std::printf("| query over gRPC p50 / p99 | %.0f / %.0f us (%zu queries) |\n", 1e6 * client::percentile(remote, 50),
              1e6 * client::percentile(remote, 99), remote.size());
  std::filesystem::remove(path);
  std::filesystem::remove(path + "-wal");
  std::filesystem::remove(path + "-shm");
  return 0;
}
