// mppi-server: the MPPI drone control service (gRPC), with health, reflection and /metrics.
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <prometheus/exposer.h>
#include <sys/resource.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <thread>

#include "core/settings_flags.hpp"
#include "core/text_file.hpp"
#include "core/version.hpp"
#include "db/schema.hpp"
#include "db/seeding_process.hpp"
#include "server/service/backend_registry.hpp"
#include "server/service/control_service.hpp"
#include "server/service/live_primitive_source.hpp"
#include "server/service/log.hpp"
#include "server/service/mission_queue.hpp"
#include "server/service/plaintext_listener.hpp"
#include "server/service/primitive_service.hpp"
#include "server/service/token_auth.hpp"

namespace {

/// --listen: HOST:PORT with a port of 0-65535 (0: any free one), or unix:PATH. gRPC took 99999 as
/// 99999 - 65536 and listened there.
std::string checkListenAddress(const std::string& address) {
  if (address.rfind("unix:", 0) == 0) return address.size() > 5 ? "" : "unix: needs a socket path";
  const auto colon = address.rfind(':');
  const std::string port = colon == std::string::npos ? "" : address.substr(colon + 1);
  if (port.empty() || port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos ||
      std::stoi(port) > 65535)
    return "a listen address is HOST:PORT with a port of 0 to 65535 (0: any free port), or unix:PATH";
  return "";
}

}  // namespace

int main(int argc, char** argv) {
  using mppi::service::logLine;
  CLI::App app{"mppi-server: MPPI control of quadrotors through 3D waypoints over gRPC"};
  std::string listen = "127.0.0.1:50051";
  std::string backend = "auto";
  std::string metrics_address = "127.0.0.1:9464";
  std::string tls_cert, tls_key;
  int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  int executor_threads = 256;
  mppi::core::MppiSettings defaults;
  bool print_settings = false;
  bool print_metrics = false;
  std::string primitive_db;
  app.add_option("--listen", listen, "gRPC listen address (HOST:PORT, or unix:PATH)")
      ->capture_default_str()
      ->check(CLI::Validator(checkListenAddress, "ADDRESS", "listen address"));
  app.add_option("--backend", backend, "rollout backend: auto (cuda when a usable GPU is present, else cpu), cpu, cuda")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "cpu", "cuda"}));
  app.add_option("--threads", threads, "CPU rollout threads (all cores by default)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  app.add_option("--executor-threads", executor_threads,
                 "session solve threads: the most sessions that solve (or wait in a GPU batch) at once")
      ->capture_default_str()
      ->check(CLI::Range(1, 65536));
  int keepalive_s = 20;
  app.add_option("--keepalive-s", keepalive_s, "HTTP/2 keepalive ping interval on client connections [s], 0 = off")
      ->capture_default_str()
      ->check(CLI::Range(0, 3600));
  mppi::service::AdmissionLimits admission;
  int max_message_bytes = 4 * 1024 * 1024;
  auto* limits =
      app.add_option_group("Admission and quotas (0: no cap); a session over one is refused with RESOURCE_EXHAUSTED");
  limits->add_option("--max-sessions", admission.max_sessions, "control sessions at once")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000000));
  limits->add_option("--max-sessions-per-peer", admission.max_sessions_per_peer, "sessions per client host")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000000));
  limits
      ->add_option("--max-work-per-session", admission.max_work_per_session,
                   "rollout work of one iteration, K * N * (1 + obstacles)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e15));
  limits->add_option("--max-total-work", admission.max_total_work, "the sum of that over all sessions")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e18));
  limits
      ->add_option("--bulk-work", admission.bulk_work,
                   "sessions with more work than this solve at background CPU priority (SCHED_IDLE)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e18));
  limits
      ->add_option("--idle-timeout-s", admission.idle_timeout_s,
                   "close a session that sends no state for this long [s]")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e6));
  limits
      ->add_option("--max-session-s", admission.max_session_s,
                   "a session older than this ends with DEADLINE_EXCEEDED at its next state [s] (0: no limit)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e9));
  limits->add_option("--max-message-bytes", max_message_bytes, "largest request message accepted")
      ->capture_default_str()
      ->check(CLI::Range(1024, 1 << 30));
  app.add_option("--metrics", metrics_address, "Prometheus /metrics address, empty to disable")->capture_default_str();
  app.add_option("--primitive-db", primitive_db,
                 "serve mppi.v1.PrimitiveService from this primitive database (mppi-db)")
      ->check(CLI::ExistingFile);
  bool no_mission_solver = false;
  app.add_flag("--no-mission-solver", no_mission_solver,
               "answer PrepareMission with FAILED_PRECONDITION instead of solving a mission's primitives into "
               "--primitive-db (a file to keep as it is)");
  app.add_option("--tls-cert", tls_cert, "PEM certificate chain: serve TLS instead of plaintext");
  std::string tls_client_ca, token_file;
  bool no_reflection = false;
  app.add_option("--tls-client-ca", tls_client_ca, "PEM CA: require and verify client certificates signed by it (mTLS)")
      ->check(CLI::ExistingFile);
  app.add_option("--token-file", token_file,
                 "file whose first line is the bearer token every call must carry (needs TLS)")
      ->check(CLI::ExistingFile);
  app.add_flag("--no-reflection", no_reflection, "do not serve gRPC server reflection");
  app.add_option("--tls-key", tls_key, "PEM private key for --tls-cert");
  app.add_flag("--print-settings-table", print_settings, "print the controller defaults as a markdown table and exit");
  app.add_flag("--print-metrics", print_metrics, "print every metric /metrics can export as a markdown table and exit");
  mppi::CudaTuning cuda_tuning;
  app.add_option("--cuda-block-threads", cuda_tuning.block_threads, "CUDA threads per block (docs/gpu.md, block size)")
      ->capture_default_str()
      ->check(CLI::IsMember({32, 64, 128}));
  app.add_option("--cuda-input", cuda_tuning.input_path,
                 "how the drones' data reach the kernel: auto (in the launch when small, else one copy), copy, mapped")
      ->transform(
          CLI::CheckedTransformer(std::map<std::string, mppi::CudaInputPath>{{"auto", mppi::CudaInputPath::kAuto},
                                                                             {"copy", mppi::CudaInputPath::kCopy},
                                                                             {"mapped", mppi::CudaInputPath::kMapped}}))
      ->default_str("auto");
  app.add_flag("!--cuda-no-split", cuda_tuning.split_rollouts,
               "one rollout a CUDA thread even in small batches, which otherwise split each block's 32 rollouts "
               "over its warps (the same bits either way; docs/gpu.md, split rollouts)");
  std::string gpu_list = "all";
  app.add_option("--gpus", gpu_list,
                 "CUDA devices to serve on: all, or ordinals like 0,1 (sessions go to the least loaded; "
                 "CUDA_VISIBLE_DEVICES applies first)")
      ->capture_default_str();
  mppi::core::addSettingFlags(
      app, defaults,
      "Session defaults (for every setting a session leaves unset; a drone preset's own, where shown, win over them)");
  app.set_version_flag("--version", std::string("mppi-server ") + mppi::kVersion);
  CLI11_PARSE(app, argc, argv);

  if (print_settings) {
    std::cout << mppi::core::settingsMarkdownTable(mppi::core::MppiSettings{});
    return 0;
  }
  if (print_metrics) {
    std::cout << mppi::service::ServiceMetrics::catalogMarkdown();
    return 0;
  }
  if (const std::string error = mppi::core::validateSettings(defaults); !error.empty()) {
    std::cerr << "mppi-server: session defaults: " << error << "\n";
    return 2;
  }
  if (tls_cert.empty() != tls_key.empty()) {
    std::cerr << "mppi-server: --tls-cert and --tls-key go together\n";
    return 2;
  }
  if (tls_cert.empty() && (!tls_client_ca.empty() || !token_file.empty())) {
    std::cerr << "mppi-server: --tls-client-ca and --token-file need --tls-cert/--tls-key (a token in plaintext is "
                 "readable on the path)\n";
    return 2;
  }

  // Every connection is a descriptor: take the hard limit (the unit sets LimitNOFILE=65536), so
  // the session caps (--max-sessions) run out long before the descriptors do. The plaintext
  // listener survives running out anyway; gRPC 1.51's, used for TLS, stops for good when accept4
  // fails with EMFILE (issue 12, finding 3).
  if (rlimit files{}; getrlimit(RLIMIT_NOFILE, &files) == 0 && files.rlim_cur < files.rlim_max) {
    files.rlim_cur = files.rlim_max;
    setrlimit(RLIMIT_NOFILE, &files);
  }

  // Blocked before any thread starts, so only the stopper thread sees them. Stop cleanly on SIGINT/SIGTERM: open
  // sessions get a short grace period.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGHUP);  // logged, never fatal: there is no configuration file to reload
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  // PrepareMission's solver runs in a helper process, forked here while this process has one
  // thread (db/seeding_process.hpp says why). It writes into --primitive-db.
  std::unique_ptr<mppi::db::SeedingProcess> seeding;
  std::string no_missions = "started with --no-mission-solver";
  if (!primitive_db.empty() && !no_mission_solver) {
    // SQLite writes its journal beside the file: the folder must be writable too.
    const std::string folder = std::filesystem::path(primitive_db).parent_path().string();
    if (access(primitive_db.c_str(), W_OK) != 0 || access(folder.empty() ? "." : folder.c_str(), W_OK) != 0) {
      no_missions = primitive_db + " (or its folder) cannot be written";
    } else {
      try {
        seeding = std::make_unique<mppi::db::SeedingProcess>(primitive_db);
      } catch (const std::exception& e) {
        no_missions = e.what();
      }
    }
  }

  mppi::service::ServiceMetrics metrics(mppi::kVersion);
  mppi::ThreadPool rollout_pool(threads);
  // Session solves run here, never on gRPC's threads. A GPU session waits in its batch, so
  // there must be a thread per session that may be in flight at once.
  mppi::ThreadPool executor(executor_threads);
  // Bulk sessions (--bulk-work) solve on background-priority threads of their own: heavy
  // clients get the cores the 100 Hz drones leave, not the other way round.
  mppi::ThreadPool bulk_rollout_pool(threads, true);
  mppi::ThreadPool bulk_executor(std::max(4, executor_threads / 8), true);
  std::vector<int> gpus;  // empty: every visible device
  if (gpu_list != "all") {
    std::stringstream in(gpu_list);
    std::string item;
    while (std::getline(in, item, ',')) {
      // At most four digits: a longer ordinal names no device and would overflow std::stoi.
      if (item.empty() || item.size() > 4 || item.find_first_not_of("0123456789") != std::string::npos) {
        std::cerr << "mppi-server: --gpus: '" << gpu_list << "' is not all or a list of ordinals like 0,1\n";
        return 2;
      }
      gpus.push_back(std::stoi(item));
    }
  }
  std::unique_ptr<mppi::service::BackendRegistry> registry;
  try {
    registry = std::make_unique<mppi::service::BackendRegistry>(
        rollout_pool, backend, [&metrics](int gpu, const mppi::BatchTiming& t) { metrics.observeGpuBatch(gpu, t); },
        cuda_tuning, gpus);
  } catch (const std::invalid_argument& e) {
    std::cerr << "mppi-server: " << e.what() << "\n";
    return 2;
  }
  mppi::service::BackendRegistry& backends = *registry;
  backends.setBulkPool(&bulk_rollout_pool);
  if (backend == "cuda" && !backends.hasCuda()) {
    std::cerr << "mppi-server: --backend cuda: " << backends.deviceDescription() << "\n";
    return 2;
  }
  if (backend == "auto")
    logLine(backends.hasCuda() ? "backend auto: using cuda on " + backends.deviceDescription()
                               : "backend auto: using cpu (" + backends.deviceDescription() + ")");

  std::unique_ptr<prometheus::Exposer> exposer;
  if (!metrics_address.empty()) {
    try {
      // civetweb's workers each wait for a request on one connection; with its defaults (2
      // workers, 30 s) two idle TCP connections kept every scrape out for 30 s. More workers, and
      // a connection that sends no request within 2 s is dropped.
      exposer = std::make_unique<prometheus::Exposer>(std::vector<std::string>{
          "listening_ports", metrics_address, "num_threads", "8", "request_timeout_ms", "2000"});
      exposer->RegisterCollectable(metrics.registry());
    } catch (const std::exception& e) {
      std::cerr << "mppi-server: cannot serve metrics on " << metrics_address << ": " << e.what() << "\n";
      return 1;
    }
  }

  // Plaintext: our own listener, which survives descriptor exhaustion (gRPC 1.51's does not).
  // Bound before the service exists so that sessions can name their peers through it.
  std::unique_ptr<mppi::service::PlaintextListener> plaintext;
  if (tls_cert.empty() && listen.rfind("unix:", 0) != 0) {
    std::string error;
    plaintext = mppi::service::PlaintextListener::bind(listen, &error);
    if (!plaintext) {
      std::cerr << "mppi-server: " << error << "\n";
      return 1;
    }
  }

  mppi::service::ServiceOptions options;
  options.defaults = defaults;
  options.admission = admission;
  if (plaintext)
    options.peer_name = [listener = plaintext.get()](const std::string& peer) { return listener->peerName(peer); };
  mppi::service::ControlService service(options, backends, executor, metrics);
  service.setBulkExecutor(&bulk_executor);

  std::unique_ptr<mppi::service::PrimitiveService> primitives;
  std::unique_ptr<mppi::service::LivePrimitiveSource> primitive_source;
  std::unique_ptr<mppi::service::MissionQueue> missions;
  if (!primitive_db.empty()) {
    try {
      if (const int from = mppi::db::migrateIfOlder(primitive_db); from > 0)
        logLine("primitive database " + primitive_db + " migrated from schema version " + std::to_string(from) +
                " to " + std::to_string(mppi::db::kSchemaVersion) +
                " (deletes with the sqlite3 shell take their bins)");
      primitives = std::make_unique<mppi::service::PrimitiveService>(primitive_db, &metrics);
      primitives->setPeerName(options.peer_name);
      if (mppi::db::opensImmutable(primitive_db))
        logLine("primitive database " + primitive_db +
                " is read as it is (its folder cannot be written): curation is not followed until a restart");
    } catch (const std::exception& e) {
      std::cerr << "mppi-server: --primitive-db: " << e.what() << "\n";
      return 1;
    }
    if (seeding) {
      missions = std::make_unique<mppi::service::MissionQueue>(*seeding, primitives->index());
      primitives->setMissionQueue(missions.get());
    } else {
      primitives->setMissionQueue(nullptr, no_missions);
      if (!no_mission_solver) logLine("missions: PrepareMission is off: " + no_missions);
    }
    // Sessions with reference = primitive query the same live index (Alg. 6 in memory).
    primitive_source = std::make_unique<mppi::service::LivePrimitiveSource>(primitives->index(), &metrics);
    service.setPrimitiveSource(primitive_source.get());
  }

  grpc::EnableDefaultHealthCheckService(true);
  if (!no_reflection) grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  std::shared_ptr<grpc::ServerCredentials> creds = grpc::InsecureServerCredentials();
  if (!tls_cert.empty()) {
    try {
      grpc::SslServerCredentialsOptions ssl;
      ssl.pem_key_cert_pairs.push_back(
          {mppi::core::readTextFile(tls_key, "--tls-key"), mppi::core::readTextFile(tls_cert, "--tls-cert")});
      if (!tls_client_ca.empty()) {
        ssl.pem_root_certs = mppi::core::readTextFile(tls_client_ca, "--tls-client-ca");
        ssl.client_certificate_request = GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY;
      }
      creds = grpc::SslServerCredentials(ssl);
      if (!token_file.empty()) {
        creds->SetAuthMetadataProcessor(
            std::make_shared<mppi::service::TokenAuthProcessor>(mppi::core::readFirstLine(token_file, "--token-file")));
      }
    } catch (const std::exception& e) {
      std::cerr << "mppi-server: " << e.what() << "\n";
      return 1;
    }
  }
  grpc::ServerBuilder builder;
  builder.SetMaxReceiveMessageSize(max_message_bytes);
  if (keepalive_s > 0) {
    // HTTP/2 pings on idle connections: a client that vanished (power loss, SIGSTOP, a cut cable)
    // is noticed and its sessions end instead of being held forever.
    builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIME_MS, keepalive_s * 1000);
    builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, std::max(1, keepalive_s / 2) * 1000);
    builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  }
  int bound_port = plaintext ? plaintext->port() : 0;
  if (!plaintext) builder.AddListeningPort(listen, creds, &bound_port);
  builder.RegisterService(&service);
  if (primitives) builder.RegisterService(primitives.get());
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (!server || bound_port == 0) {
    std::cerr << "mppi-server: cannot listen on " << listen << "\n";
    return 1;
  }
  if (plaintext) plaintext->start(server.get(), [&metrics] { metrics.countRefusedConnection(); });
  // grpc.health.v1 answers "" (the whole server) by default; the services by their names too, as
  // health checkers that ask per service expect (they got NOT_FOUND).
  if (auto* health = server->GetHealthCheckService()) {
    health->SetServingStatus(mppi::v1::ControlService::service_full_name(), true);
    if (primitives) health->SetServingStatus(mppi::v1::PrimitiveService::service_full_name(), true);
  }

  std::thread stopper([&] {
    int sig = 0;
    for (;;) {
      sigwait(&signals, &sig);
      if (sig != SIGHUP) break;
      logLine(
          "SIGHUP: nothing to reload (settings come from the command line, the primitive database is followed live)");
    }
    logLine(std::string("signal ") + (sig == SIGTERM ? "SIGTERM" : "SIGINT") + ": shutting down");
    if (plaintext) plaintext->stop();
    if (missions) missions->stop();  // a mission being solved is answered UNAVAILABLE; its solved primitives stay
    backends.cancelSolves();         // a long CPU solve stops within a chunk instead of delaying the exit
    // The metrics server takes about 2 s to stop after a scrape (its workers wait out a
    // keep-alive read): stop it beside the sessions' grace period, not after it.
    std::thread metrics_stopper([&exposer] { exposer.reset(); });
    server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
    metrics_stopper.join();
  });

  const bool unix_socket = listen.rfind("unix:", 0) == 0;  // local: its file's permissions guard it
  const std::string host = listen.substr(0, listen.rfind(':'));
  if (tls_cert.empty() && !unix_socket && host != "127.0.0.1" && host != "localhost" && host != "[::1]")
    logLine("WARNING: listening on " + listen +
            " beyond loopback without TLS: anyone on the network can fly these "
            "drones; give --tls-cert/--tls-key (and --tls-client-ca or --token-file)");
  logLine("mppi-server listening on " + listen + (unix_socket ? "" : " (port " + std::to_string(bound_port) + ")") +
          (tls_cert.empty()        ? " plaintext"
           : tls_client_ca.empty() ? " TLS"
                                   : " mTLS") +
          (token_file.empty() ? "" : " +token") + ", backend " + backends.defaultBackend() + ", " +
          std::to_string(threads) + " threads" +
          (exposer ? ", metrics on http://" + metrics_address + "/metrics" : "") +
          (primitives ? ", primitives from " + primitive_db : ""));
  server->Wait();
  stopper.join();
  return 0;
}
