// Time-optimal solver benchmark (issue 5), one core: solve-time distribution of Alg. 3's
// 3-waypoint primitives, where the time goes (IPOPT vs derivative evaluation), and the split-S
// reference (rpg_time_optimal's track) with its grid convergence.
//   trajopt_bench [--primitives N] [--nodes M] [--split-s-nodes M1 M2 ...]
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <vector>

#include "db/primitive_generator.hpp"
#include "db/trajopt/split_s_track.hpp"

using namespace mppi;

namespace {

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size() - 1) + 0.5))];
}

struct Row {
  double wall, ipopt, derivatives, flight;
  int iterations;
  bool passed;
};

Row solveAndCheck(const trajopt::TimeOptimalProblem& problem, const trajopt::SolverOptions& options,
                  trajopt::SolutionReport* report_out = nullptr) {
  const trajopt::TimeOptimalSolution s = trajopt::solveTimeOptimal(problem, options);
  const trajopt::SolutionReport report = trajopt::checkSolution(problem, s);
  auto derivative_time = [](const trajopt::SolveStage& st) {
    return st.evaluations.jacobian_s + st.evaluations.hessian_s + st.evaluations.value_s;
  };
  Row r;
  r.wall = s.point_mass.wall_s + s.full_model.wall_s;
  r.derivatives = derivative_time(s.point_mass) + derivative_time(s.full_model);
  r.ipopt = r.wall - r.derivatives;
  r.flight = s.total_time_s;
  r.iterations = s.point_mass.iterations + s.full_model.iterations;
  r.passed = report.passed;
  if (report_out) *report_out = report;
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"trajopt_bench: time-optimal solver timings (one core)"};
  int primitives = 50;
  int nodes = trajopt::SolverOptions{}.nodes_per_segment;
  std::vector<int> split_nodes{10, 20, 40};
  app.add_option("--primitives", primitives, "random 3-waypoint tracks (Alg. 3 seeds 1..N)")->capture_default_str();
  app.add_option("--nodes", nodes, "intervals per segment for the primitives")->capture_default_str();
  app.add_option("--split-s-nodes", split_nodes, "intervals per segment for the split-S runs (0: skip)");
  CLI11_PARSE(app, argc, argv);
  split_nodes.erase(std::remove(split_nodes.begin(), split_nodes.end(), 0), split_nodes.end());

  const core::DroneParameters drone = *core::findDronePreset("thesis-sim");
  db::GeneratorParams gen;
  gen.solver.nodes_per_segment = nodes;
  std::vector<double> wall, ipopt, derivatives, iterations;
  int passed = 0;
  for (int seed = 1; seed <= primitives; ++seed) {
    const Row r = solveAndCheck(db::trackProblem(drone, static_cast<std::uint64_t>(seed), gen), gen.solver);
    wall.push_back(r.wall);
    ipopt.push_back(r.ipopt);
    derivatives.push_back(r.derivatives);
    iterations.push_back(r.iterations);
    passed += r.passed;
  }
  if (primitives > 0) {
    double sum_ipopt = 0, sum_der = 0;
    for (size_t i = 0; i < wall.size(); ++i) sum_ipopt += ipopt[i], sum_der += derivatives[i];
    std::printf("thesis-sim, %d random 3-waypoint tracks (seeds 1..%d, r 3-6 m, tolerance %.1f m), %d intervals/segment\n\n",
                primitives, primitives, gen.tolerance_m, nodes);
    std::printf("| solve time median [s] | p90 [s] | max [s] | iterations median (both stages) | checks passed | IPOPT share | derivative share |\n");
    std::printf("| --- | --- | --- | --- | --- | --- | --- |\n");
    std::printf("| %.3f | %.3f | %.3f | %.0f | %d/%d | %.0f %% | %.0f %% |\n\n", percentile(wall, 0.5), percentile(wall, 0.9),
                percentile(wall, 1.0), percentile(iterations, 0.5), passed, primitives,
                100.0 * sum_ipopt / (sum_ipopt + sum_der), 100.0 * sum_der / (sum_ipopt + sum_der));
  }
  if (!split_nodes.empty()) {
    std::printf("split-S (rpg_time_optimal track.yaml, end at rest, tolerance 0.3 m, g 9.801, omega_z <= 3 rad/s)\n\n");
    std::printf("| intervals/segment | time [s] | vs 17.60 s | solve [s] | iterations | IPOPT [s] | derivatives [s] | max defect per interval / open loop | lower bound [s] | checks |\n");
    std::printf("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
    for (int m : split_nodes) {
      trajopt::SolverOptions options;
      options.nodes_per_segment = m;
      trajopt::SolutionReport report;
      const Row r = solveAndCheck(trajopt::splitSProblem(), options, &report);
      std::printf("| %d | %.4f | %+.2f %% | %.2f | %d | %.2f | %.2f | %.1e / %.1e | %.3f | %s |\n", m, r.flight,
                  100.0 * (r.flight / 17.60 - 1.0), r.wall, r.iterations, r.ipopt, r.derivatives, report.max_interval_defect,
                  report.max_state_defect,
                  report.lower_bound_s, report.summary().c_str());
      std::fflush(stdout);
    }
  }
  return 0;
}
