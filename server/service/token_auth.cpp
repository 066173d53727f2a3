#include "server/service/token_auth.hpp"

namespace mppi::service {

bool constantTimeEquals(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

grpc::Status TokenAuthProcessor::Process(const InputMetadata& auth_metadata, grpc::AuthContext* /*context*/,
                                         OutputMetadata* consumed_auth_metadata,
                                         OutputMetadata* /*response_metadata*/) {
  const auto it = auth_metadata.find("authorization");
  if (it == auth_metadata.end() || !constantTimeEquals(std::string(it->second.data(), it->second.size()), expected_)) {
    return {grpc::StatusCode::UNAUTHENTICATED, "a valid bearer token is required (authorization metadata)"};
  }
  consumed_auth_metadata->insert(
      {"authorization", std::string(it->second.data(), it->second.size())});  // not passed on
  return grpc::Status::OK;
}

}  // namespace mppi::service
