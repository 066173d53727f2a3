// libFuzzer target (issue 12): bytes -> mppi-db's JSON import (parse, check, resample, store in
// an in-memory database). Exceptions are the clear errors the import gives; crashes and
// sanitizer reports are findings.
#include <cstdint>
#include <exception>
#include <string>

#include "core/drone_model.hpp"
#include "db/primitive_json.hpp"
#include "db/primitive_store.hpp"

using namespace mppi;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    auto raws = db::parsePrimitivesJson(text, "fuzz.json");
    if (raws.empty() || raws.size() > 8) return 0;
    db::PrimitiveStore store(":memory:", db::OpenMode::kCreate);
    store.putModel(*core::findDronePreset("thesis-sim"), db::BinParams{});
    store.importAll(std::move(raws), 0.01f);
  } catch (const std::exception&) {
    // refused with a message: what the import should do with bad input
  }
  return 0;
}
