// The primitive database: schema, import/export, Alg. 4 bins, Alg. 5-6 queries, live refresh.
#include <SQLiteCpp/Database.h>
#include <SQLiteCpp/Statement.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "db/course_flight.hpp"
#include "db/primitive_index.hpp"
#include "db/primitive_json.hpp"
#include "db/primitive_merge.hpp"
#include "db/primitive_store.hpp"
#include "db/schema.hpp"
#include "db/stop_signals_held.hpp"
#include "tests/support/synthetic_primitives.hpp"
#include "tests/support/test_factories.hpp"

namespace mppi {
namespace {

namespace fs = std::filesystem;

class DbTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("mppi-db-test-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    path_ = (dir_ / "primitives.db").string();
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::unique_ptr<db::PrimitiveStore> freshStore() {
    auto store = std::make_unique<db::PrimitiveStore>(path_, db::OpenMode::kCreate);
    store->putModel(*core::findDronePreset("thesis-sim"), db::BinParams{});
    return store;
  }
  std::vector<db::RawPrimitive> synthetic(int count, unsigned seed) {
    std::mt19937 rng(seed);
    std::vector<db::RawPrimitive> out;
    for (int i = 0; i < count; ++i) out.push_back(test::syntheticPrimitive(test::randomTrack(rng), test::thesisModel(), "thesis-sim"));
    return out;
  }

  fs::path dir_;
  std::string path_;
};

TEST_F(DbTest, SchemaIsVersionedStrictAndUsesWalAndForeignKeys) {
  auto store = freshStore();
  auto& db = store->database();
  EXPECT_EQ(db.execAndGet("PRAGMA user_version").getInt(), db::kSchemaVersion);
  EXPECT_EQ(db.execAndGet("PRAGMA journal_mode").getString(), "wal");
  EXPECT_EQ(db.execAndGet("PRAGMA foreign_keys").getInt(), 1);
  EXPECT_THROW(db.exec("INSERT INTO primitive_bin VALUES ('x', 0, 0, 1, 0)"), SQLite::Exception);  // STRICT
  EXPECT_EQ(db.execAndGet("SELECT count(*) FROM sqlite_schema WHERE name = 'primitive_summary'").getInt(), 1);
}

TEST_F(DbTest, ImportExportRoundTripKeepsEverySample) {
  auto store = freshStore();
  const auto ids = store->importAll(synthetic(5, 1), 0.01f);
  ASSERT_EQ(ids.size(), 5u);
  std::vector<db::Primitive> stored;
  for (auto id : ids) stored.push_back(*store->get(id));
  const std::string file = (dir_ / "export.json").string();
  db::writePrimitivesJson(stored, file);

  db::PrimitiveStore other((dir_ / "other.db").string(), db::OpenMode::kCreate);
  other.putModel(*core::findDronePreset("thesis-sim"), db::BinParams{});
  const auto again = other.importAll(db::readPrimitivesJson(file), 0.01f);
  for (size_t i = 0; i < ids.size(); ++i) {
    const auto a = stored[i], b = *other.get(again[i]);
    ASSERT_EQ(a.states.size(), b.states.size());
    for (size_t j = 0; j < a.states.size(); ++j) {
      EXPECT_NEAR(a.states[j].position.x, b.states[j].position.x, 1e-5f);
      EXPECT_NEAR(a.states[j].orientation.z, b.states[j].orientation.z, 1e-5f);
      EXPECT_NEAR(a.controls[j].thrust, b.controls[j].thrust, 1e-5f);
      EXPECT_NEAR(a.rotor_thrusts[j][2], b.rotor_thrusts[j][2], 1e-5f);
    }
    EXPECT_EQ(a.provenance.solver, b.provenance.solver);
  }
}

TEST_F(DbTest, ImportingTheSameFileTwiceStoresNothingTheSecondTime) {
  auto store = freshStore();
  std::vector<db::RawPrimitive> raws = synthetic(4, 21);
  raws[1].primitive.provenance.seed = 17;  // a generated one: known by its seed, solver and tolerance
  size_t there = 99;
  const auto ids = store->importAll(raws, 0.01f, {}, &there);
  EXPECT_EQ(there, 0u);
  const auto again = store->importAll(raws, 0.01f, {}, &there);
  EXPECT_EQ(there, 4u);
  EXPECT_EQ(again, ids);  // the stored copies' ids
  EXPECT_EQ(store->database().execAndGet("SELECT count(*) FROM primitive").getInt(), 4);
  // A primitive with other states is new, even for the same waypoints.
  raws[0].primitive.states.back().position.x += 0.5f;
  store->importAll({raws[0]}, 0.01f, {}, &there);
  EXPECT_EQ(there, 0u);
  EXPECT_EQ(store->database().execAndGet("SELECT count(*) FROM primitive").getInt(), 5);
}

TEST_F(DbTest, ImportResamplesMovesToOriginAndCompletesInputs) {
  auto store = freshStore();
  auto raws = synthetic(1, 2);  // sampled every 20 ms
  const auto id = store->importPrimitive(raws[0], 0.01f);
  const auto p = *store->get(id);
  EXPECT_FLOAT_EQ(p.time_step_s, 0.01f);
  EXPECT_NEAR(core::norm(p.states.front().position), 0.0f, 1e-6f);  // Alg. 3 line 5
  EXPECT_NEAR(static_cast<float>(p.states.size() - 1) * 0.01f, 2.0f * static_cast<float>(raws[0].primitive.states.size() - 1) * 0.01f, 0.011f);
  const auto m = test::thesisModel();
  for (size_t j = 0; j < p.states.size(); ++j) {
    EXPECT_NEAR(std::sqrt(core::dot(p.states[j].orientation, p.states[j].orientation)), 1.0f, 1e-5f);  // slerp keeps unit
    for (float t : p.rotor_thrusts[j]) {
      EXPECT_GE(t, m.rotor_min);
      EXPECT_LE(t, m.rotor_max);
    }
  }
}

TEST_F(DbTest, EveryStateIsInTheBinOfAlg4) {
  auto store = freshStore();
  store->importAll(synthetic(10, 3), 0.01f);
  const db::BinParams bins;
  SQLite::Statement q(store->database(),
                      "SELECT b.primitive_id, b.state_index, b.bin_xy, b.bin_z FROM primitive_bin b ORDER BY 1, 2");
  std::int64_t last_id = -1;
  db::Primitive p;
  long rows = 0;
  while (q.executeStep()) {
    const auto id = q.getColumn(0).getInt64();
    if (id != last_id) p = *store->get(last_id = id);
    const auto& s = p.states[q.getColumn(1).getInt()].position;
    const float d_xy = std::sqrt(s.x * s.x + s.y * s.y);
    EXPECT_EQ(q.getColumn(2).getInt(), static_cast<int>(std::floor(d_xy / bins.alpha_xy_m)));
    EXPECT_EQ(q.getColumn(3).getInt(), static_cast<int>(std::floor((s.z - bins.z_min_m) / bins.alpha_z_m)));
    ++rows;
  }
  EXPECT_EQ(rows, store->stats("thesis-sim").states);
  EXPECT_TRUE(store->check().empty());
}

/// A hand-built primitive: straight along +x to (4, 0, 0), then along +y to (4, 3, 0).
db::RawPrimitive lShaped() {
  db::RawPrimitive raw;
  auto& p = raw.primitive;
  p.model = "thesis-sim";
  p.waypoints = {core::Vec3{}, core::Vec3{4, 0, 0}, core::Vec3{4, 3, 0}};
  p.time_step_s = 0.01f;
  for (int i = 0; i <= 70; ++i) {
    core::State s;
    s.position = i <= 40 ? core::Vec3{0.1f * static_cast<float>(i), 0, 0} : core::Vec3{4, 0.1f * static_cast<float>(i - 40), 0};
    s.velocity = i < 40 ? core::Vec3{10, 0, 0} : core::Vec3{0, 10, 0};
    p.states.push_back(s);
    p.controls.push_back({8.34f, {}});
  }
  return raw;
}

TEST_F(DbTest, QueryFindsTheHandBuiltPrimitiveAndItsTransformPassesW2AndNearW3) {
  auto store = freshStore();
  const auto id = store->importPrimitive(lShaped(), 0.01f);
  store->importAll(synthetic(20, 4), 0.01f);  // distractors
  auto index = db::PrimitiveIndex::load(store->database());
  // The same shape, turned by 90 degrees and placed at (10, 10, 5).
  const core::Vec3 w1{10, 10, 5}, w2{10, 14, 5}, w3{7, 14, 5};
  const auto r = index->query("thesis-sim", w1, w2, w3);
  EXPECT_EQ(r.source, db::QuerySource::kBin);
  EXPECT_EQ(r.primitive_id, id);
  EXPECT_NEAR(core::norm(r.states.front().position - w1), 0.0f, 1e-4f);
  EXPECT_LT(core::norm(r.states[r.w2_index].position - w2), 0.1f);
  EXPECT_LT(r.w3_distance_m, 0.11f);
  EXPECT_LT(core::norm(r.states[r.w3_index].position - w3), 0.11f);
  EXPECT_GT(r.w3_index, r.w2_index);
  // Velocities turned with the positions: the first leg now flies along +y.
  EXPECT_NEAR(r.states[5].velocity.y, 10.0f, 1e-3f);
}

TEST_F(DbTest, RotatingTheTripletAboutZRotatesTheSamePrimitive) {
  auto store = freshStore();
  store->importAll(synthetic(200, 5), 0.01f);
  auto index = db::PrimitiveIndex::load(store->database());
  std::mt19937 rng(6);
  int compared = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const auto pts = test::randomTrack(rng);
    const core::Vec3 w1 = pts[1], w2 = pts[2], w3 = pts[3];
    const auto a = index->query("thesis-sim", w1, w2, w3);
    if (a.source == db::QuerySource::kLinearInterpolation) continue;
    const float yaw = 1.1f;
    const core::Quat q = core::yawQuat(yaw);
    const auto b = index->query("thesis-sim", w1, w1 + core::rotate(q, w2 - w1), w1 + core::rotate(q, w3 - w1));
    ASSERT_EQ(a.primitive_id, b.primitive_id) << "trial " << trial;
    for (size_t j = 0; j < a.states.size(); j += 10) {
      const core::Vec3 expected = w1 + core::rotate(q, a.states[j].position - w1);
      EXPECT_LT(core::norm(b.states[j].position - expected), 1e-3f);
    }
    ++compared;
  }
  EXPECT_GT(compared, 5);
}

TEST_F(DbTest, EmptyBinFallsBackToNeighboursThenToLinearInterpolation) {
  auto store = freshStore();
  store->importPrimitive(lShaped(), 0.01f);
  auto index = db::PrimitiveIndex::load(store->database());
  // The primitive lies in the plane z = 0 (bin_z 40); a w2 0.6 m higher lands in bin_z 41,
  // which is empty, with the primitive's states one bin below it.
  const core::Vec3 w1{0, 0, 0};
  const auto up = index->query("thesis-sim", w1, {4.0f, 0.0f, 0.6f}, {4.0f, 3.0f, 0.6f});
  EXPECT_EQ(up.source, db::QuerySource::kNeighbourBin);
  EXPECT_NE(up.primitive_id, 0);
  const auto far = index->query("thesis-sim", w1, {0.0f, 0.0f, 9.0f}, {0.0f, 3.0f, 9.0f});
  EXPECT_EQ(far.source, db::QuerySource::kLinearInterpolation);
  EXPECT_EQ(far.primitive_id, 0);
  EXPECT_NEAR(far.states.back().position.y, 3.0f, 1e-5f);
  EXPECT_THROW(index->query("no-such-model", w1, w1, w1), std::out_of_range);
  // A controller's query builds no interpolation (its reference falls back by itself): legs of
  // 20 km took 50 MB and 0.4 s a query that way.
  const auto none = index->queryPrimitiveOnly("thesis-sim", w1, {0.0f, 0.0f, 9.0f}, {0.0f, 3.0f, 9.0f});
  EXPECT_EQ(none.source, db::QuerySource::kLinearInterpolation);
  EXPECT_TRUE(none.states.empty());
  const auto huge = index->queryPrimitiveOnly("thesis-sim", w1, {1e4f, 1e4f, 1e4f}, {-1e4f, 1e4f, -1e4f});
  EXPECT_TRUE(huge.states.empty());
  EXPECT_EQ(index->queryPrimitiveOnly("thesis-sim", w1, {4.0f, 0.0f, 0.6f}, {4.0f, 3.0f, 0.6f}).primitive_id,
            up.primitive_id);
}

TEST_F(DbTest, DeletingAPrimitiveCascadesToItsBins) {
  auto store = freshStore();
  const auto ids = store->importAll(synthetic(3, 7), 0.01f);
  auto& db = store->database();
  EXPECT_GT(db.execAndGet("SELECT count(*) FROM primitive_bin WHERE primitive_id = " + std::to_string(ids[1])).getInt(), 0);
  db.exec("DELETE FROM primitive WHERE id = " + std::to_string(ids[1]));  // as a curator would, in plain SQL
  EXPECT_EQ(db.execAndGet("SELECT count(*) FROM primitive_bin WHERE primitive_id = " + std::to_string(ids[1])).getInt(), 0);
  EXPECT_GT(db.execAndGet("SELECT count(*) FROM primitive_bin WHERE primitive_id = " + std::to_string(ids[0])).getInt(), 0);
  db.exec("DELETE FROM drone_model WHERE name = 'thesis-sim'");
  EXPECT_EQ(db.execAndGet("SELECT count(*) FROM primitive").getInt(), 0);
  EXPECT_EQ(db.execAndGet("SELECT count(*) FROM primitive_bin").getInt(), 0);
}

TEST_F(DbTest, DeletingWithForeignKeysOffAsTheSqliteShellDoesLeavesNoOrphans) {
  std::vector<std::int64_t> ids;
  { ids = freshStore()->importAll(synthetic(3, 7), 0.01f); }
  SQLite::Database curator(path_, SQLite::OPEN_READWRITE);  // a plain connection: foreign keys off
  ASSERT_EQ(curator.execAndGet("PRAGMA foreign_keys").getInt(), 0);
  curator.exec(
      "INSERT INTO generation_log (model_id, seed, status, primitive_id, flight_time_s, solve_time_s, "
      "iterations) SELECT model_id, 1, 'stored', id, 1, 1, 1 FROM primitive WHERE id = " +
      std::to_string(ids[1]));
  curator.exec("DELETE FROM primitive WHERE id = " + std::to_string(ids[1]));
  EXPECT_EQ(
      curator.execAndGet("SELECT count(*) FROM primitive_bin WHERE primitive_id = " + std::to_string(ids[1])).getInt(),
      0);
  EXPECT_TRUE(curator.execAndGet("SELECT primitive_id FROM generation_log WHERE seed = 1").isNull());
  EXPECT_GT(
      curator.execAndGet("SELECT count(*) FROM primitive_bin WHERE primitive_id = " + std::to_string(ids[0])).getInt(),
      0);
  curator.exec("DELETE FROM drone_model WHERE name = 'thesis-sim'");
  for (const char* table : {"primitive", "primitive_bin", "generation_log"})
    EXPECT_EQ(curator.execAndGet(std::string("SELECT count(*) FROM ") + table).getInt(), 0) << table;
}

TEST_F(DbTest, AVersion2FileIsReadAsItIsAndMigratingItDropsItsOrphans) {
  std::vector<std::int64_t> ids;
  { ids = freshStore()->importAll(synthetic(2, 7), 0.01f); }
  {  // what a version 2 file could hold: a primitive deleted by the sqlite3 shell, its bins left
    SQLite::Database old(path_, SQLite::OPEN_READWRITE);
    old.exec("DROP TRIGGER primitive_deleted; DROP TRIGGER drone_model_deleted; PRAGMA user_version = 2");
    old.exec("DELETE FROM primitive WHERE id = " + std::to_string(ids[1]));
  }
  {
    db::PrimitiveStore reader(path_, db::OpenMode::kReadOnly);  // read as it is, not migrated
    EXPECT_EQ(reader.database().execAndGet("PRAGMA user_version").getInt(), 2);
    EXPECT_FALSE(reader.check().empty());  // the orphaned bins
  }
  // What the server does at start-up with a file it can write (said in its log).
  EXPECT_EQ(db::migrateIfOlder(path_), 2);
  EXPECT_EQ(db::migrateIfOlder(path_), 0);  // current now: nothing to do
  db::PrimitiveStore writer(path_, db::OpenMode::kReadWrite);
  EXPECT_EQ(writer.database().execAndGet("PRAGMA user_version").getInt(), db::kSchemaVersion);
  EXPECT_EQ(writer.check(), std::vector<std::string>{});
  EXPECT_EQ(writer.stats("thesis-sim").primitives, 1);
}

TEST_F(DbTest, ACourseFlightIsStoredByCourseAndToleranceAndTheIndexServesTheLoosestAllowed) {
  auto store = freshStore();
  auto& db = store->database();
  const std::int64_t model = db.execAndGet("SELECT id FROM drone_model WHERE name = 'thesis-sim'").getInt64();
  const std::vector<core::Vec3> waypoints = {{2, 0, 5}, {4, 1, 5}, {5, 3, 6}};
  const std::string course = db::courseKey(waypoints, {});
  auto flight = [&](double tolerance, float x_end) {
    db::CourseFlight f;
    f.model = "thesis-sim";
    f.course = course;
    f.tolerance_m = tolerance;
    f.time_step_s = 0.01f;
    f.states = {test::stateAt({0, 0, 5}), test::stateAt({x_end / 2, 0, 5}), test::stateAt({x_end, 0, 5})};
    f.waypoint_times_s = {0.005f, 0.01f, 0.02f};
    f.solver = "test";
    return f;
  };
  const std::int64_t loose = db::storeCourseFlight(db, model, flight(0.45, 1.0f));
  const std::int64_t tight = db::storeCourseFlight(db, model, flight(0.2, 2.0f));
  EXPECT_NE(loose, tight);
  // Solved again at a tolerance already stored: that row is replaced, not added.
  EXPECT_EQ(db::storeCourseFlight(db, model, flight(0.45, 3.0f)), loose);
  EXPECT_EQ(db.execAndGet("SELECT count(*) FROM course_flight").getInt(), 2);

  const auto found = db::findCourseFlight(db, "thesis-sim", course, 0.45);
  ASSERT_TRUE(found.has_value());
  EXPECT_FLOAT_EQ(found->states.back().position.x, 3.0f);
  EXPECT_EQ(found->waypoint_times_s, (std::vector<float>{0.005f, 0.01f, 0.02f}));
  EXPECT_FALSE(db::findCourseFlight(db, "mrs-x500", course, 0.45).has_value());

  // The key is the course bit for bit: another waypoint or an obstacle is another course.
  std::vector<core::Vec3> moved = waypoints;
  moved[2].z += 0.001f;
  EXPECT_NE(db::courseKey(moved, {}), course);
  core::Obstacle pillar;
  pillar.center = {3, 0, 0};
  pillar.radius = 0.3f;
  EXPECT_NE(db::courseKey(waypoints, {pillar}), course);
  EXPECT_EQ(db::courseKey(waypoints, {}), course);

  const auto index = db::PrimitiveIndex::load(db);
  const db::CourseFlight* allowed = index->courseFlight("thesis-sim", course, 0.5);
  ASSERT_NE(allowed, nullptr);
  EXPECT_EQ(allowed->id, loose);
  ASSERT_NE(index->courseFlight("thesis-sim", course, 0.3), nullptr);
  EXPECT_EQ(index->courseFlight("thesis-sim", course, 0.3)->id, tight);
  EXPECT_EQ(index->courseFlight("thesis-sim", course, 0.1), nullptr);

  // A row a curator made unflyable with SQL fails the load, as a primitive's does: states that are
  // no attitude, or waypoint times out of order or beyond the flight.
  db.exec("UPDATE course_flight SET states = zeroblob(length(states)) WHERE id = " + std::to_string(tight));
  EXPECT_THROW(db::PrimitiveIndex::load(db), std::runtime_error);
  db.exec("DELETE FROM course_flight WHERE id = " + std::to_string(tight));
  EXPECT_NO_THROW(db::PrimitiveIndex::load(db));
  {
    SQLite::Statement late(db, "UPDATE course_flight SET waypoint_times = ?1 WHERE id = ?2");
    const float times[3] = {0.005f, 0.004f, 0.02f};
    late.bind(1, times, sizeof times);
    late.bind(2, loose);
    late.exec();
  }
  EXPECT_THROW(db::PrimitiveIndex::load(db), std::runtime_error);
  // Deleting the model with foreign keys off (the sqlite3 shell) removes its flights too.
  db.exec("PRAGMA foreign_keys = OFF; DELETE FROM drone_model WHERE id = " + std::to_string(model));
  EXPECT_EQ(db.execAndGet("SELECT count(*) FROM course_flight").getInt(), 0);
}

TEST_F(DbTest, AFailedImportLeavesNothingBehind) {
  auto store = freshStore();
  auto raws = synthetic(3, 8);
  raws[2].primitive.states[4].velocity.x = NAN;
  EXPECT_THROW(store->importAll(raws, 0.01f), std::invalid_argument);
  EXPECT_EQ(store->stats("thesis-sim").primitives, 0);
  raws[2].primitive.model = "unknown-drone";
  raws[2].primitive.states[4].velocity.x = 0.0f;
  EXPECT_THROW(store->importAll(raws, 0.01f), std::runtime_error);
  EXPECT_EQ(store->stats("thesis-sim").primitives, 0);
}

TEST_F(DbTest, CorruptForeignAndNewerFilesAreRefusedClearly) {
  const std::string garbage = (dir_ / "garbage.db").string();
  std::ofstream(garbage) << std::string(8192, 'x');
  try {
    db::PrimitiveStore s(garbage, db::OpenMode::kReadWrite);
    FAIL() << "opened a corrupt file";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open as a primitive database"), std::string::npos) << e.what();
  }
  const std::string foreign = (dir_ / "foreign.db").string();
  {
    SQLite::Database f(foreign, SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
    f.exec("CREATE TABLE invoices (id INTEGER PRIMARY KEY)");
  }
  try {
    db::PrimitiveStore s(foreign, db::OpenMode::kReadWrite);
    FAIL() << "opened a foreign file";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("not an mppi primitive database"), std::string::npos) << e.what();
  }
  { freshStore()->database().exec("PRAGMA user_version = 99"); }
  try {
    db::PrimitiveStore s(path_, db::OpenMode::kReadWrite);
    FAIL() << "opened a newer schema";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("newer"), std::string::npos) << e.what();
  }
  EXPECT_THROW(db::PrimitiveStore((dir_ / "missing.db").string(), db::OpenMode::kReadOnly), std::runtime_error);
  // An empty file read (a server's --primitive-db) is not "schema version 0": it says how to make one.
  const std::string empty = (dir_ / "empty.db").string();
  { std::ofstream create(empty); }  // zero bytes
  try {
    db::PrimitiveStore s(empty, db::OpenMode::kReadOnly);
    FAIL() << "served an empty file";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("init"), std::string::npos) << e.what();
  }
}

TEST_F(DbTest, ARowWrittenWithSqlThatCannotBeFlownIsNeverServed) {
  std::vector<std::int64_t> ids;
  {
    auto store = freshStore();
    ids = store->importAll(synthetic(3, 12), 0.01f);
  }
  db::LivePrimitiveIndex live(path_, std::chrono::hours(1));  // refreshed by hand below
  ASSERT_EQ(live.snapshot()->primitives("thesis-sim"), 3u);
  const std::string row = std::to_string(ids[1]);
  test::overwriteStoredStateFloat(path_, ids[1], 2 * 13 + 7, NAN);  // state 2's velocity x
  try {
    live.refresh();
    FAIL() << "a NaN sample was loaded";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("primitive " + row + " is not flyable: state 2: not finite"), std::string::npos) << what;
  }
  EXPECT_EQ(live.errors(), 1u);
  EXPECT_NE(live.lastError().find("not flyable"), std::string::npos);
  EXPECT_EQ(live.snapshot()->primitives("thesis-sim"), 3u);  // the last good snapshot keeps serving
  {
    // `mppi-db check` names what the server refuses (it said "ok" to this file), and a state
    // moved to another bin by SQL, which the counts of bin rows did not see.
    SQLite::Database db(path_, SQLite::OPEN_READWRITE);
    db.exec("UPDATE primitive_bin SET bin_xy = bin_xy + 7 WHERE primitive_id = " + std::to_string(ids[2]) +
            " AND state_index = 4");
    const auto problems = db::PrimitiveStore(path_, db::OpenMode::kReadOnly).check();
    ASSERT_EQ(problems.size(), 2u);
    EXPECT_NE(problems[0].find("primitive " + row + " is not flyable: state 2: not finite"), std::string::npos);
    EXPECT_NE(problems[1].find("primitive " + std::to_string(ids[2]) +
                               ": 1 bin rows not where Alg. 4 puts their state (first: state 4)"),
              std::string::npos)
        << problems[1];
    db.exec("UPDATE primitive_bin SET bin_xy = bin_xy - 7 WHERE primitive_id = " + std::to_string(ids[2]) +
            " AND state_index = 4");
  }
  {
    SQLite::Database db(path_, SQLite::OPEN_READWRITE);
    db.exec("PRAGMA foreign_keys = ON; DELETE FROM primitive WHERE id = " + row);  // the fix
  }
  live.refresh();
  EXPECT_EQ(live.snapshot()->primitives("thesis-sim"), 2u);
  EXPECT_EQ(live.lastError(), "");
}

TEST_F(DbTest, ImportRefusesSamplesNoDroneCanFly) {
  auto store = freshStore();
  auto raws = synthetic(1, 13);
  raws[0].primitive.states[3].velocity.x = 500.0f;
  try {
    store->importAll(raws, 0.01f);
    FAIL() << "imported a 500 m/s state";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("speed above 100 m/s"), std::string::npos) << e.what();
  }
  EXPECT_EQ(store->stats("thesis-sim").primitives, 0);
}

TEST_F(DbTest, AFileInAFolderNoOneMayWriteIsReadAsItIs) {
  // A WAL file is read through a -shm beside it; in a read-only folder (a k8s read-only volume)
  // SQLite cannot make one, and the server refused to start ("attempt to write a readonly
  // database").
  {
    auto store = freshStore();
    store->importAll(synthetic(20, 12), 0.01f);
  }  // the last connection closed: no -wal or -shm left
  ASSERT_FALSE(fs::exists(path_ + "-shm"));
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    int rc = 3;
    // As root (CI) the folder's mode would not stop us: become nobody, for whom it is read-only.
    if (::geteuid() == 0 ? ::setgid(65534) == 0 && ::setuid(65534) == 0 : ::chmod(dir_.c_str(), 0555) == 0) {
      try {
        rc = db::opensImmutable(path_) ? 2 : 1;
        if (rc == 2) {
          db::LivePrimitiveIndex live(path_, std::chrono::milliseconds(20));
          std::mt19937 rng(13);
          const auto pts = test::randomTrack(rng);
          rc = live.snapshot()->primitives("thesis-sim") == 20 &&
                       !live.snapshot()->query("thesis-sim", pts[1], pts[2], pts[3]).states.empty()
                   ? 0
                   : 4;
        }
      } catch (const std::exception& e) {
        std::fprintf(stderr, "%s\n", e.what());
        rc = 5;
      }
    }
    ::_exit(rc);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ::chmod(dir_.c_str(), 0755);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "1: not detected, 3: could not drop the right to write, 4: wrong answers, "
                                       "5: refused";
}

TEST_F(DbTest, LiveIndexKeepsAnsweringWhileAnotherProcessCurates) {
  {
    auto store = freshStore();
    store->importAll(synthetic(100, 9), 0.01f);
  }
  const pid_t child = ::fork();  // before any thread exists in this test
  ASSERT_GE(child, 0);
  if (child == 0) {  // the curator: delete and insert in a loop for ~1.5 s
    int rc = 0;
    try {
      db::PrimitiveStore curator(path_, db::OpenMode::kReadWrite);
      std::mt19937 rng(10);
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(1500);
      while (std::chrono::steady_clock::now() < deadline) {
        auto ids = curator.ids("thesis-sim");
        curator.remove(ids[rng() % ids.size()]);
        curator.importPrimitive(test::syntheticPrimitive(test::randomTrack(rng), test::thesisModel(), "thesis-sim"), 0.01f);
      }
    } catch (...) {
      rc = 1;
    }
    ::_exit(rc);
  }
  db::LivePrimitiveIndex live(path_, std::chrono::milliseconds(20));
  std::mt19937 rng(11);
  long queries = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(1700);
  while (std::chrono::steady_clock::now() < deadline) {
    const auto pts = test::randomTrack(rng);
    const auto r = live.snapshot()->query("thesis-sim", pts[1], pts[2], pts[3]);
    ASSERT_FALSE(r.states.empty());
    ++queries;
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "the curator process failed";
  EXPECT_GT(queries, 100);
  EXPECT_GT(live.reloads(), 2u);  // the server saw the curator's changes without a restart
  live.refresh();
  EXPECT_EQ(live.snapshot()->primitives("thesis-sim"), 100u);
}

}  // namespace
}  // namespace mppi

namespace mppi {
namespace {

/// `mppi-db merge`: shards of a generation run joined into one file.
class MergeTest : public DbTest {
 protected:
  /// A database at `name` with `count` synthetic primitives; seeded ones carry seeds from `first_seed`.
  std::string shard(const std::string& name, int count, unsigned rng_seed, std::int64_t first_seed) {
    std::string path = (dir_ / name).string();
    db::PrimitiveStore store(path, db::OpenMode::kCreate);
    store.putModel(*core::findDronePreset("thesis-sim"), db::BinParams{});
    auto raws = synthetic(count, rng_seed);
    for (int i = 0; i < count; ++i) {
      raws[i].primitive.provenance.seed = first_seed > 0 ? first_seed + i : 0;
      raws[i].primitive.provenance.solver = "ipopt-test";
    }
    store.importAll(std::move(raws), 0.01f);
    return path;
  }
  static long count(const std::string& path, const std::string& sql) {
    SQLite::Database db(path);
    return db.execAndGet(sql).getInt64();
  }
};

TEST_F(MergeTest, ShardsJoinWithTheirBinsProvenanceAndDataRange) {
  const std::string a = shard("a.db", 5, 1, 1), b = shard("b.db", 4, 2, 6), c = shard("c.db", 3, 3, 0);
  std::ostringstream progress;
  const db::MergeSummary r = db::mergeDatabases(path_, {a, b, c}, progress);
  EXPECT_EQ(r.added, 12);
  EXPECT_EQ(r.duplicates, 0);
  EXPECT_EQ(r.models_added, 1);
  EXPECT_NE(progress.str().find("b.db: 4 added"), std::string::npos) << progress.str();
  db::PrimitiveStore merged(path_, db::OpenMode::kReadOnly);
  EXPECT_TRUE(merged.check().empty());
  EXPECT_EQ(count(path_, "SELECT count(*) FROM primitive"), 12);
  const long bins = count(a, "SELECT count(*) FROM primitive_bin") + count(b, "SELECT count(*) FROM primitive_bin") +
                    count(c, "SELECT count(*) FROM primitive_bin");
  EXPECT_EQ(count(path_, "SELECT count(*) FROM primitive_bin"), bins);
  // Every source primitive is in the merged file sample for sample, with its seed and solver.
  SQLite::Database db(path_);
  for (const std::string& source : {a, b, c}) {
    SQLite::Statement attach(db, "ATTACH DATABASE ? AS s");
    attach.bind(1, source);
    attach.exec();
    EXPECT_EQ(db.execAndGet("SELECT count(*) FROM s.primitive q WHERE NOT EXISTS (SELECT 1 FROM main.primitive p WHERE "
                            "p.states = q.states AND p.controls = q.controls AND p.seed = q.seed AND p.solver = q.solver "
                            "AND p.created_at = q.created_at)")
                  .getInt(),
              0)
        << source;
    // The merged data range covers every source's.
    EXPECT_EQ(db.execAndGet("SELECT count(*) FROM s.drone_model q, main.drone_model p WHERE p.name = q.name AND "
                            "(p.range_xy_max_m < q.range_xy_max_m OR p.range_z_min_m > q.range_z_min_m OR "
                            "p.range_z_max_m < q.range_z_max_m)")
                  .getInt(),
              0)
        << source;
    db.exec("DETACH DATABASE s");
  }
}

TEST_F(MergeTest, MergingAgainOrOverlappingShardsAddsNothingTwice) {
  const std::string a = shard("a.db", 4, 1, 1), again = shard("again.db", 4, 1, 1), seedless = shard("c.db", 2, 3, 0);
  std::ostringstream progress;
  db::mergeDatabases(path_, {a, seedless}, progress);
  const db::MergeSummary r = db::mergeDatabases(path_, {a, again, seedless}, progress);
  EXPECT_EQ(r.added, 0);
  EXPECT_EQ(r.duplicates, 10);  // by seed (a, again) and by states (seedless)
  EXPECT_EQ(count(path_, "SELECT count(*) FROM primitive"), 6);
}

TEST_F(MergeTest, AStoredSeedReplacesAFailedOneInTheLog) {
  const std::string a = shard("a.db", 1, 1, 7);
  {
    db::PrimitiveStore target(path_, db::OpenMode::kCreate);
    target.putModel(*core::findDronePreset("thesis-sim"), db::BinParams{});
    target.database().exec(
        "INSERT INTO generation_log (model_id, seed, status, reason, flight_time_s, solve_time_s, iterations) "
        "VALUES (1, 7, 'failed', 'did not converge', 0, 1, 3000)");
    SQLite::Database source(a, SQLite::OPEN_READWRITE);
    source.exec("INSERT INTO generation_log (model_id, seed, status, primitive_id, flight_time_s, solve_time_s, iterations) "
                "VALUES (1, 7, 'stored', 1, 2.5, 0.6, 80)");
  }
  std::ostringstream progress;
  EXPECT_EQ(db::mergeDatabases(path_, {a}, progress).log_rows, 1);
  SQLite::Database db(path_);
  EXPECT_EQ(db.execAndGet("SELECT status FROM generation_log WHERE seed = 7").getString(), "stored");
  EXPECT_EQ(db.execAndGet("SELECT primitive_id FROM generation_log WHERE seed = 7").getInt64(),
            db.execAndGet("SELECT id FROM primitive WHERE seed = 7").getInt64());
}

TEST_F(MergeTest, CourseFlightsTravelWithTheirModelAndTheTargetsOwnAreKept) {
  const std::string a = shard("a.db", 1, 1, 1), b = shard("b.db", 1, 2, 5);
  auto flight = [](const std::string& course, float x_end) {
    db::CourseFlight f;
    f.model = "thesis-sim";
    f.course = course;
    f.tolerance_m = 0.2;
    f.states = {test::stateAt({0, 0, 5}), test::stateAt({x_end, 0, 5})};
    f.waypoint_times_s = {0.01f};
    f.solver = "test";
    return f;
  };
  for (const auto& [file, x] : {std::pair{a, 1.0f}, std::pair{b, 2.0f}}) {
    SQLite::Database db(file, SQLite::OPEN_READWRITE);
    db::storeCourseFlight(db, 1, flight("shared", x));
    if (file == b) db::storeCourseFlight(db, 1, flight("only-b", x));
  }
  std::ostringstream progress;
  EXPECT_EQ(db::mergeDatabases(path_, {a, b}, progress).course_flights, 2);  // a's shared, b's only-b
  EXPECT_NE(progress.str().find("b.db: 1 added, 0 already present, 0 log rows, 1 course flights"), std::string::npos)
      << progress.str();
  SQLite::Database merged(path_);
  const auto shared = db::findCourseFlight(merged, "thesis-sim", "shared", 0.2);
  ASSERT_TRUE(shared.has_value());
  EXPECT_FLOAT_EQ(shared->states.back().position.x, 1.0f);  // the one merged first stays
  EXPECT_TRUE(db::findCourseFlight(merged, "thesis-sim", "only-b", 0.2).has_value());
}

TEST_F(MergeTest, ADifferentModelOrAForeignFileIsRefusedAndTheTargetKept) {
  const std::string a = shard("a.db", 3, 1, 1), b = shard("b.db", 2, 2, 10);
  std::ostringstream progress;
  db::mergeDatabases(path_, {a}, progress);
  {
    SQLite::Database source(b, SQLite::OPEN_READWRITE);
    source.exec("UPDATE drone_model SET alpha_xy_m = alpha_xy_m * 2");
  }
  try {
    db::mergeDatabases(path_, {b}, progress);
    FAIL() << "a model with other bin resolutions was merged";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("alpha_xy_m"), std::string::npos) << e.what();
  }
  const std::string text = (dir_ / "notes.txt").string();
  std::ofstream(text) << "not a database";
  EXPECT_THROW(db::mergeDatabases(path_, {text}, progress), std::runtime_error);
  EXPECT_THROW(db::mergeDatabases(path_, {(dir_ / "missing.db").string()}, progress), std::runtime_error);
  EXPECT_THROW(db::mergeDatabases(path_, {path_}, progress), std::runtime_error);
  EXPECT_EQ(count(path_, "SELECT count(*) FROM primitive"), 3);
  EXPECT_TRUE(db::PrimitiveStore(path_, db::OpenMode::kReadOnly).check().empty());
}

// A Ctrl-C during an export's write waits for the file to be in place, then takes effect.
volatile sig_atomic_t g_interrupts = 0;
void countInterrupt(int) { g_interrupts = g_interrupts + 1; }

TEST(StopSignalsHeld, AStopDuringTheWriteTakesEffectWhenItEnds) {
  struct sigaction count {
  }, before{};
  count.sa_handler = countInterrupt;
  sigemptyset(&count.sa_mask);
  ASSERT_EQ(sigaction(SIGINT, &count, &before), 0);
  g_interrupts = 0;
  {
    const db::StopSignalsHeld held;
    raise(SIGINT);
    EXPECT_EQ(g_interrupts, 0);  // held back while the file is written
    sigset_t pending;
    sigpending(&pending);
    EXPECT_EQ(sigismember(&pending, SIGINT), 1);
  }
  EXPECT_EQ(g_interrupts, 1);  // delivered as the guard ends
  sigaction(SIGINT, &before, nullptr);
}

}  // namespace
}  // namespace mppi
