#pragma once
// Bearer-token check on every call (issue 12, access): gRPC's AuthMetadataProcessor on the TLS
// credentials compares "authorization: Bearer <token>" with the operator's token in constant
// time; a call without it, or with another, ends UNAUTHENTICATED before any service code runs.
#include <grpcpp/security/auth_metadata_processor.h>

#include <string>

namespace mppi::service {

class TokenAuthProcessor final : public grpc::AuthMetadataProcessor {
 public:
  explicit TokenAuthProcessor(std::string token) : expected_("Bearer " + std::move(token)) {}
  bool IsBlocking() const override { return false; }  // a string compare: run it inline
  grpc::Status Process(const InputMetadata& auth_metadata, grpc::AuthContext* context,
                       OutputMetadata* consumed_auth_metadata, OutputMetadata* response_metadata) override;

 private:
  std::string expected_;
};

/// Equal lengths and bytes, in time that depends on the lengths only.
bool constantTimeEquals(const std::string& a, const std::string& b);

}  // namespace mppi::service
