#include "core/data_files.hpp"

#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <vector>

namespace mppi::core {

std::string shippedDataFile(const std::string& relative) {
  namespace fs = std::filesystem;
  std::vector<fs::path> roots{"data"};
  const char* env = std::getenv("MPPI_DATA_DIR");
  if (env != nullptr && *env != '\0') roots.emplace_back(env);
#ifdef MPPI_CHECKOUT_DATA_DIR
  roots.emplace_back(MPPI_CHECKOUT_DATA_DIR);
#endif
  std::string looked;
  for (const fs::path& root : roots) {
    const fs::path candidate = root / relative;
    std::error_code ec;
    if (fs::is_regular_file(candidate, ec)) return candidate.string();
    looked += (looked.empty() ? "" : ", ") + candidate.string();
  }
  if (env == nullptr || *env == '\0') looked += " ($MPPI_DATA_DIR is not set)";
  throw std::runtime_error("shipped data file " + relative + " not found: looked for " + looked +
                           "; set MPPI_DATA_DIR to the data/ folder of a checkout");
}

}  // namespace mppi::core
