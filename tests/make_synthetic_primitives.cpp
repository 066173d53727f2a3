// make_synthetic_primitives: writes N synthetic primitives (tests/synthetic_primitives.hpp) in
// mppi-db's import format, for tests, benchmarks and trying the tool before real ones exist.
#include <CLI/CLI.hpp>
#include <random>

#include "db/primitive_json.hpp"
#include "tests/support/synthetic_primitives.hpp"

int main(int argc, char** argv) {
  CLI::App app{"make_synthetic_primitives: synthetic motion primitives as mppi-db import JSON"};
  int count = 100;
  unsigned seed = 1;
  std::string out, model = "thesis-sim";
  app.add_option("--count", count, "primitives")->capture_default_str()->check(CLI::Range(1, 1000000));
  app.add_option("--seed", seed, "random seed")->capture_default_str();
  app.add_option("--model", model, "drone preset")->capture_default_str();
  app.add_option("out", out, "output JSON file")->required();
  CLI11_PARSE(app, argc, argv);
  const auto preset = mppi::core::findDronePreset(model);
  if (!preset) {
    std::fprintf(stderr, "make_synthetic_primitives: unknown preset '%s'\n", model.c_str());
    return 2;
  }
  const auto m = mppi::core::makeDroneModel(*preset);
  std::mt19937 rng(seed);
  std::vector<mppi::db::Primitive> list;
  for (int i = 0; i < count; ++i) {
    auto raw = mppi::test::syntheticPrimitive(mppi::test::randomTrack(rng), m, model);
    raw.primitive.provenance.seed = i;
    list.push_back(std::move(raw.primitive));
  }
  mppi::db::writePrimitivesJson(list, out);
  return 0;
}
