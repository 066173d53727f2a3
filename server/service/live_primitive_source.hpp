#pragma once
// PrimitiveSource over the live in-memory index that PrimitiveService answers from (Alg. 6 on
// an immutable snapshot; never SQL on the control path).
#include "db/primitive_index.hpp"
#include "server/mppi/primitive_source.hpp"
#include "server/service/service_metrics.hpp"

namespace mppi::service {

class LivePrimitiveSource final : public PrimitiveSource {
 public:
  /// `metrics` may be null; otherwise every query is timed in mppi_primitive_query_duration_seconds.
  LivePrimitiveSource(const db::LivePrimitiveIndex& index, ServiceMetrics* metrics) : index_(index), metrics_(metrics) {}
  std::optional<PrimitiveMatch> find(const std::string& model, core::Vec3 w1, core::Vec3 w2,
                                     core::Vec3 w3) const override;
  std::optional<CourseFlightMatch> findCourseFlight(const std::string& model, const std::vector<core::Vec3>& waypoints,
                                                    const std::vector<core::Obstacle>& obstacles,
                                                    double max_tolerance_m) const override;
  std::size_t primitiveCount(const std::string& model) const override;

 private:
  const db::LivePrimitiveIndex& index_;
  ServiceMetrics* metrics_;
};

}  // namespace mppi::service
