#pragma once
// `mppi-db merge`: joins primitive databases (the shards of a generation job array, or files
// curated apart) into one. Primitives keep their provenance and bins; one already present is
// skipped (the same model, solver, tolerance and seed, or for seedless imports the same states),
// so a merge can be rerun and shards may overlap. Each source is merged in one transaction: a
// failure leaves the target as it was before that source.
#include <iosfwd>
#include <string>
#include <vector>

namespace mppi::db {

struct MergeSummary {
  long added = 0;       ///< primitives copied
  long duplicates = 0;  ///< primitives already in the target
  long log_rows = 0;    ///< generation_log rows copied or upgraded (failed -> stored)
  int models_added = 0;
  long course_flights = 0;  ///< course flights copied (those of a course the target has are kept)
};

/// Merges `sources` into `target` (created when missing), one progress line per source.
/// Throws std::runtime_error when a source is not a primitive database, is the target itself,
/// or holds a model whose parameters or bin resolutions differ from the target's model of that
/// name (their bins would not agree).
MergeSummary mergeDatabases(const std::string& target, const std::vector<std::string>& sources, std::ostream& progress);

}  // namespace mppi::db
