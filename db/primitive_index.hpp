#pragma once
// The read-only in-memory index a server queries (Alg. 5-6). A snapshot is immutable; the live
// index watches the file (PRAGMA data_version) and swaps in a fresh snapshot after a curator's
// change, so a query never waits for SQLite or for a writer.
#include <atomic>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "db/bin_index.hpp"
#include "db/course_flight.hpp"
#include "db/primitive.hpp"

namespace SQLite {
class Database;
}

namespace mppi::db {

enum class QuerySource {
  kBin,                  ///< a primitive through the bin of w2 - w1
  kNeighbourBin,         ///< the bin was empty; found in one of its 8 neighbours
  kLinearInterpolation,  ///< nothing fitted: straight lines w1 -> w2 -> w3 (Alg. 6 line 20)
};
const char* toString(QuerySource s);

struct QueryResult {
  QuerySource source = QuerySource::kLinearInterpolation;
  std::int64_t primitive_id = 0;  ///< 0 for linear interpolation
  float rotation_rad = 0.0f;      ///< the yaw applied to the stored primitive
  float w3_distance_m = 0.0f;     ///< how close the transformed primitive passes w3
  int w2_index = 0;               ///< sample nearest to w2 (j2)
  int w3_index = 0;               ///< sample nearest to w3 after it (j3)
  float time_step_s = 0.0f;
  std::vector<core::State> states;  ///< in the world frame, starting at w1
  std::vector<core::Control> controls;
  std::vector<RotorThrusts> rotor_thrusts;
};

class PrimitiveIndex {
 public:
  /// Reads every model and primitive (one read transaction, a consistent snapshot).
  static std::shared_ptr<const PrimitiveIndex> load(SQLite::Database& db);

  bool hasModel(const std::string& model) const { return models_.count(model) != 0; }
  size_t primitives(const std::string& model) const;
  /// Alg. 6 for the triplet; `fallback_speed_m_s` paces the linear interpolation. Throws
  /// std::out_of_range for an unknown model.
  QueryResult query(const std::string& model, core::Vec3 w1, core::Vec3 w2, core::Vec3 w3,
                    float fallback_speed_m_s = 4.0f) const;
  /// The same without building the linear interpolation when no primitive is found (its result
  /// then has source kLinearInterpolation and no states): for a controller, whose reference falls
  /// back by itself. The interpolation of a session's 20 km legs took 50 MB and 0.4 s a query.
  QueryResult queryPrimitiveOnly(const std::string& model, core::Vec3 w1, core::Vec3 w2, core::Vec3 w3) const;
  std::int64_t dataVersion() const { return data_version_; }
  /// The stored flight of course `course` (courseKey) for `model` with the largest tolerance at
  /// most `max_tolerance_m`, or null.
  const CourseFlight* courseFlight(const std::string& model, const std::string& course, double max_tolerance_m) const;

 private:
  /// Alg. 6; without a fallback speed no linear interpolation is built.
  QueryResult search(const std::string& model, core::Vec3 w1, core::Vec3 w2, core::Vec3 w3,
                     std::optional<float> fallback_speed_m_s) const;
  /// A run of consecutive states of one primitive inside one cell (a primitive that crosses a
  /// cell twice has two runs).
  struct Run {
    int primitive;  ///< index into primitives
    int first;
    int last;
  };
  /// Positions as separate x, y, z arrays, so the closest-state scans vectorize.
  struct Positions {
    std::vector<float> x, y, z;
  };
  struct ModelIndex {
    BinParams bins;
    float time_step_s = 0.01f;
    std::vector<Primitive> primitives;
    std::vector<Positions> positions;
    std::unordered_map<std::int64_t, std::vector<Run>> cells;  ///< key(bin_xy, bin_z)
  };
  /// Unsigned shifts: a query outside the data's range has negative bins, and shifting a negative
  /// int is undefined (found by primitive_request_fuzz). Same keys as before for every stored bin.
  static std::int64_t key(BinKey b) {
    return static_cast<std::int64_t>((static_cast<std::uint64_t>(static_cast<std::uint32_t>(b.xy)) << 32) |
                                     static_cast<std::uint32_t>(b.z));
  }

  std::unordered_map<std::string, ModelIndex> models_;
  std::vector<CourseFlight> course_flights_;  ///< few: one per prepared mission
  std::int64_t data_version_ = 0;
};

/// Why Alg. 6 may not be asked about a triplet, or "" when it may: coordinates finite and within
/// +-core::kMaxAbsPositionM, consecutive waypoints 0.2-100 m apart (a repeated waypoint has no
/// time-optimal flight; a 1e5 m leg made the linear fallback 170 MB). The server's QueryPrimitive
/// and `mppi-db query` refuse by it, so both answer the same triplets.
std::string tripletProblem(core::Vec3 w1, core::Vec3 w2, core::Vec3 w3);
constexpr double kMinTripletLegM = 0.2;
constexpr double kMaxTripletLegM = 100.0;

/// Which file a path names now (inode and device; exists = false when it names none).
struct FileIdentity {
  bool exists = false;
  std::uint64_t inode = 0, device = 0;
  bool operator==(const FileIdentity& o) const { return exists == o.exists && inode == o.inode && device == o.device; }
  bool operator!=(const FileIdentity& o) const { return !(*this == o); }
};
FileIdentity fileIdentityOf(const std::string& path);

/// A PrimitiveIndex that follows the file: a background thread polls PRAGMA data_version on its
/// own read-only connection and reloads when another connection committed. A file replaced under
/// the same path (`mv new.db primitives.db`: another inode) is reopened and loaded; a file that
/// cannot be read keeps the last good snapshot serving and reports the error (lastError()).
class LivePrimitiveIndex {
 public:
  /// `on_error` (optional) hears each new error of the background checks once, and "" when
  /// the file loads well again: a server logs them, so a curator's bad edit is not silent.
  explicit LivePrimitiveIndex(const std::string& path, std::chrono::milliseconds poll = std::chrono::milliseconds(200),
                              std::function<void(const std::string&)> on_error = nullptr);
  ~LivePrimitiveIndex();
  LivePrimitiveIndex(const LivePrimitiveIndex&) = delete;
  LivePrimitiveIndex& operator=(const LivePrimitiveIndex&) = delete;

  std::shared_ptr<const PrimitiveIndex> snapshot() const { return std::atomic_load(&current_); }
  std::uint64_t reloads() const { return reloads_.load(); }
  /// How often the file at the path was found replaced and reopened.
  std::uint64_t reopens() const { return reopens_.load(); }
  /// Failed checks or loads so far, and the last one's message ("" while the file reads well).
  std::uint64_t errors() const { return errors_.load(); }
  std::string lastError() const;
  const std::string& path() const { return path_; }
  /// Checks the file now and reloads when it changed (tests; the poller does this itself).
  /// Throws when the file cannot be read; the last snapshot stays.
  void refresh();

 private:
  void pollLoop(std::chrono::milliseconds poll);
  /// Reopens the connection when the path names another file than the one open.
  void reopenIfReplaced();

  std::string path_;
  FileIdentity opened_;
  std::unique_ptr<SQLite::Database> db_;
  std::shared_ptr<const PrimitiveIndex> current_;
  std::mutex refresh_mutex_;
  std::int64_t seen_version_ = -1;
  std::atomic<std::uint64_t> reloads_{0};
  std::atomic<std::uint64_t> reopens_{0};
  std::atomic<std::uint64_t> errors_{0};
  mutable std::mutex error_mutex_;
  std::string last_error_;
  std::function<void(const std::string&)> on_error_;
  std::mutex stop_mutex_;
  std::condition_variable stop_cv_;
  bool stopping_ = false;
  std::thread poller_;
};

}  // namespace mppi::db
