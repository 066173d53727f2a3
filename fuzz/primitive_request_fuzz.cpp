// libFuzzer target (issue 12): bytes -> a PrimitiveService request (Query, Get, List or
// PrepareMission, by the first byte; PrepareMission's validation only: no solver runs here) -> the service over loopback gRPC, against a synthetic database made once.
// Crashes, sanitizer reports and non-finite states in an OK answer are findings.
#include <grpcpp/grpcpp.h>
#include <unistd.h>

#include <google/protobuf/stubs/logging.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <memory>

#include "client/control_client.hpp"
#include "db/primitive_store.hpp"
#include "mppi/v1/primitives.grpc.pb.h"
#include "server/service/primitive_service.hpp"
#include "tests/support/loopback_server.hpp"
#include "tests/support/synthetic_primitives.hpp"

using namespace mppi;

namespace {

struct Fixture {
  Fixture() {
    path = (std::filesystem::temp_directory_path() / ("mppi-fuzz-" + std::to_string(::getpid()) + ".db")).string();
    std::filesystem::remove(path);
    test::writeSyntheticDatabase(path, 20, 1);
    service = std::make_unique<service::PrimitiveService>(path, nullptr);
    server = std::make_unique<test::LoopbackServer>(service.get());
    stub = v1::PrimitiveService::NewStub(client::connect(server->address()));
  }
  std::string path;
  std::unique_ptr<service::PrimitiveService> service;
  std::unique_ptr<test::LoopbackServer> server;
  std::unique_ptr<v1::PrimitiveService::Stub> stub;
};

Fixture& fixture() {
  static Fixture* f = new Fixture();  // lives for the process: libFuzzer exits without unwinding
  return *f;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  google::protobuf::SetLogHandler(nullptr);  // invalid UTF-8 in string fields is refused, not news
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  Fixture& f = fixture();
  const void* body = data + 1;
  const int body_size = static_cast<int>(size - 1);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  switch (data[0] % 4) {
    case 0: {
      v1::QueryPrimitiveRequest req;
      if (!req.ParseFromArray(body, body_size)) return 0;
      v1::QueryPrimitiveResponse resp;
      if (f.stub->QueryPrimitive(&ctx, req, &resp).ok())
        for (float v : resp.trajectory().states())
          if (!std::isfinite(v)) std::abort();  // an OK answer with NaN states
      return 0;
    }
    case 1: {
      v1::GetPrimitiveRequest req;
      if (!req.ParseFromArray(body, body_size)) return 0;
      v1::GetPrimitiveResponse resp;
      f.stub->GetPrimitive(&ctx, req, &resp);
      return 0;
    }
    case 3: {
      v1::PrepareMissionRequest req;
      if (!req.ParseFromArray(body, body_size)) return 0;
      v1::PrepareMissionResponse resp;
      const grpc::Status status = f.stub->PrepareMission(&ctx, req, &resp);
      // Without a solver the best a valid request can get is FAILED_PRECONDITION.
      if (status.ok()) std::abort();
      return 0;
    }
    default: {
      v1::ListPrimitivesRequest req;
      if (!req.ParseFromArray(body, body_size)) return 0;
      v1::ListPrimitivesResponse resp;
      f.stub->ListPrimitives(&ctx, req, &resp);
      return 0;
    }
  }
}
