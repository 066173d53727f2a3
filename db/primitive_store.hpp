#pragma once
// The primitive database on SQLite: drone models, primitives (states and inputs as float32
// BLOBs), and the bin table of Alg. 4. Import resamples, moves to the origin, completes both
// input forms and bins in one transaction, so a failed import leaves nothing behind.
#include <SQLiteCpp/Database.h>

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "db/bin_index.hpp"
#include "core/drone_model.hpp"
#include "db/primitive.hpp"
#include "db/schema.hpp"

namespace mppi::db {

struct ModelRecord {
  std::int64_t id = 0;
  core::DroneParameters drone;
  BinParams bins;
  float range_xy_max_m = 0.0f, range_z_min_m = 0.0f, range_z_max_m = 0.0f;
};

struct PrimitiveSummary {
  std::int64_t id = 0;
  std::string model;
  float duration_s = 0.0f;
  float length_m = 0.0f;
  int state_count = 0;
};

struct ListFilter {
  std::string model;           ///< empty: all
  float min_duration_s = 0.0f, max_duration_s = 1e30f;
  float min_length_m = 0.0f, max_length_m = 1e30f;
  std::int64_t after_id = 0;   ///< paging: ids greater than this
  int limit = 100;
};

struct StoreStats {
  std::string model;
  std::int64_t primitives = 0;
  std::int64_t states = 0;
  std::int64_t bins_filled = 0;  ///< distinct (bin_xy, bin_z) with at least one state
  std::int64_t bin_rows = 0;
  BinParams bins;
  float range_xy_max_m = 0.0f, range_z_min_m = 0.0f, range_z_max_m = 0.0f;
};

/// The import input: samples at `times` (any spacing) or, when times is empty, at
/// primitive.time_step_s already.
struct RawPrimitive {
  Primitive primitive;
  std::vector<double> times;
};

class PrimitiveStore {
 public:
  PrimitiveStore(const std::string& path, OpenMode mode);

  /// Adds or updates a drone model and its bin resolutions.
  std::int64_t putModel(const core::DroneParameters& drone, const BinParams& bins);
  std::optional<ModelRecord> model(const std::string& name);
  std::vector<ModelRecord> models();

  /// Resamples to `time_step_s`, moves to the origin, completes inputs, stores, bins. Throws
  /// std::invalid_argument (bad data) or std::runtime_error (unknown model, SQLite).
  std::int64_t importPrimitive(RawPrimitive raw, float time_step_s);
  /// Many at once in one transaction; `progress` is called after each. A primitive the file
  /// already holds (as `mppi-db merge` tells: a generated one by model, seed, solver and
  /// tolerance, one without a seed by its states) is not stored again: its id stands in the
  /// result, and `already_there` (when given) counts them.
  std::vector<std::int64_t> importAll(std::vector<RawPrimitive> raws, float time_step_s,
                                      const std::function<void(size_t done, size_t total)>& progress = {},
                                      size_t* already_there = nullptr);

  std::optional<Primitive> get(std::int64_t id);
  std::vector<PrimitiveSummary> list(const ListFilter& filter);
  std::vector<std::int64_t> ids(const std::string& model);
  bool remove(std::int64_t id);
  /// Recomputes every bin and the data range of a model (after changing its resolutions).
  void reindex(const std::string& model, const std::function<void(size_t done, size_t total)>& progress = {});
  StoreStats stats(const std::string& model);
  /// Integrity problems, empty when the file is healthy.
  std::vector<std::string> check();

  SQLite::Database& database() { return db_; }

 private:
  std::int64_t insertProcessed(const ModelRecord& m, const Primitive& p);
  /// check()'s part that decodes every primitive: flyable samples, each state in its Alg. 4 bin.
  void checkSamplesAndBins(std::vector<std::string>& problems);
  /// The id of a stored copy of `p` (processed as insertProcessed stores it), or 0.
  std::int64_t existingCopy(const ModelRecord& m, const Primitive& p);
  void binPrimitive(const ModelRecord& m, std::int64_t id, const Primitive& p);
  void growRange(const ModelRecord& m, const Primitive& p);

  SQLite::Database db_;
};

/// Decodes a primitive row's BLOBs (shared by the store and the in-memory index).
void decodeSamples(const void* states, int states_bytes, const void* rotors, int rotor_bytes, const void* controls,
                   int control_bytes, Primitive* out);

/// What a controller may track: every sample finite, positions within +-1e4 m of the
/// primitive's frame, speeds and body rates within 100 (m/s, rad/s; the bounds a session's
/// states get), unit quaternions. Returns "" or the first violation ("state 3: ..."). The
/// import path checks it, and so does the index for rows that a curator wrote with SQL.
std::string implausibleSamples(const Primitive& p);

}  // namespace mppi::db
