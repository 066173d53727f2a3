#pragma once
// The multiple-shooting NLP, as an IPOPT TNLP, for any interval model of shooting_model.hpp.
//
// Formulation (ours, argued in docs/time-optimal.md): the flight is cut into one segment per
// waypoint; segment s has `nodes_per_segment` intervals of its own length h_s, and its last
// node must lie within the tolerance of waypoint s. Minimise M * sum_s h_s. Compared with CPC's
// complementary progress constraints this has no complementarity (IPOPT converges in tens of
// iterations, not thousands) and far fewer variables; the waypoint order is fixed, which is what
// a track is. Variables, in order:
//   for k = 0 .. K-1: x_k (kStates), u_k (kInputs);   x_K;   h_0 .. h_{S-1}
// Constraints:
//   x_{k+1} - F(x_k, u_k, h_s(k)) = 0           (kStates per interval)
//   c(u_k) <= 0                                 (kPath per interval)
//   |p_{(s+1) M} - w_s|^2 <= tolerance^2        (one per segment)
//   g_o(p_k) >= 1                               (per interior node and obstacle, keep_out.hpp)
// Bounds: x_0 fixed to the start; state and input bounds; the end node's own bounds (end
// velocity, end attitude); h in [h_min, h_max].
#include <IpTNLP.hpp>

#include <array>
#include <chrono>
#include <cstring>
#include <vector>

#include "db/trajopt/interval_derivatives.hpp"
#include "db/trajopt/keep_out.hpp"

namespace mppi::trajopt {

template <class Model>
struct ShootingSpec {
  Model model;
  int nodes_per_segment = 0;
  std::vector<std::array<double, 3>> waypoints;  ///< one segment each; the last is the end
  double tolerance = 0.0;                        ///< > 0
  std::array<double, Model::kStates> start{};
  std::array<double, Model::kStates> state_lower{}, state_upper{};  ///< nodes 1 .. K-1
  std::array<double, Model::kStates> end_lower{}, end_upper{};      ///< node K
  std::array<double, Model::kInputs> input_lower{}, input_upper{};
  double h_min = 1e-4, h_max = 0.5;
  std::vector<KeepOut> keep_outs;     ///< obstacles, at nodes 1 .. K-1 (the end lies at the last waypoint)
  std::vector<double> initial_guess;  ///< the full variable vector
};

/// Where the time of one solve went (IPOPT's own work is the rest of the wall time).
struct EvaluationTimes {
  double jacobian_s = 0.0, hessian_s = 0.0, value_s = 0.0;
};

template <class Model>
class ShootingNlp : public Ipopt::TNLP {
 public:
  using D = IntervalDerivatives<Model>;
  static constexpr int kX = Model::kStates, kU = Model::kInputs, kC = Model::kPathConstraints;
  static constexpr int kZ = kX + kU;  ///< stride of one interval's variables
  static constexpr int kV = D::kVars;  ///< local variables of an interval: x, u, h

  explicit ShootingNlp(const ShootingSpec<Model>& spec)
      : spec_(spec),
        segments_(static_cast<int>(spec.waypoints.size())),
        intervals_(segments_ * spec.nodes_per_segment) {}

  int variableCount() const { return intervals_ * kZ + kX + segments_; }
  int stateIndex(int node) const { return node * kZ; }
  int inputIndex(int k) const { return k * kZ + kX; }
  int stepIndex(int segment) const { return intervals_ * kZ + kX + segment; }
  int segmentOf(int k) const { return k / spec_.nodes_per_segment; }

  const std::vector<double>& solution() const { return solution_; }
  Ipopt::SolverReturn status() const { return status_; }
  const EvaluationTimes& times() const { return times_; }

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac, Ipopt::Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = variableCount();
    m = intervals_ * (kX + kC) + segments_ + keepOutRows();
    nnz_jac = intervals_ * (kX + kX * (kZ + 1) + kC * kU) + segments_ * 3 + keepOutRows() * 3;
    nnz_h = intervals_ * (kZ * (kZ + 1) / 2 + kZ) + segments_ + 3;
    style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* xl, Ipopt::Number* xu, Ipopt::Index m, Ipopt::Number* gl,
                       Ipopt::Number* gu) override {
    for (int k = 0; k <= intervals_; ++k) {
      const int i = stateIndex(k);
      for (int j = 0; j < kX; ++j) {
        xl[i + j] = k == 0 ? spec_.start[j] : k == intervals_ ? spec_.end_lower[j] : spec_.state_lower[j];
        xu[i + j] = k == 0 ? spec_.start[j] : k == intervals_ ? spec_.end_upper[j] : spec_.state_upper[j];
      }
      if (k == intervals_) break;
      for (int j = 0; j < kU; ++j) {
        xl[inputIndex(k) + j] = spec_.input_lower[j];
        xu[inputIndex(k) + j] = spec_.input_upper[j];
      }
    }
    for (int s = 0; s < segments_; ++s) {
      xl[stepIndex(s)] = spec_.h_min;
      xu[stepIndex(s)] = spec_.h_max;
    }
    int r = 0;
    for (int k = 0; k < intervals_; ++k)
      for (int j = 0; j < kX; ++j, ++r) gl[r] = gu[r] = 0.0;
    for (int k = 0; k < intervals_; ++k)
      for (int j = 0; j < kC; ++j, ++r) {
        gl[r] = -2e19;
        gu[r] = 0.0;
      }
    for (int s = 0; s < segments_; ++s, ++r) {
      gl[r] = -2e19;
      gu[r] = spec_.tolerance * spec_.tolerance;
    }
    for (int i = 0; i < keepOutRows(); ++i, ++r) {
      gl[r] = 1.0;
      gu[r] = 2e19;
    }
    return r == m && n == variableCount();
  }

  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z, Ipopt::Number*, Ipopt::Number*,
                          Ipopt::Index, bool init_lambda, Ipopt::Number*) override {
    if (!init_x || init_z || init_lambda || static_cast<int>(spec_.initial_guess.size()) != n) return false;
    std::memcpy(x, spec_.initial_guess.data(), sizeof(double) * n);
    return true;
  }

  bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& f) override {
    f = 0.0;
    for (int s = 0; s < segments_; ++s) f += spec_.nodes_per_segment * x[stepIndex(s)];
    return true;
  }

  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number*, bool, Ipopt::Number* grad) override {
    std::fill(grad, grad + n, 0.0);
    for (int s = 0; s < segments_; ++s) grad[stepIndex(s)] = spec_.nodes_per_segment;
    return true;
  }

  bool eval_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Number* g) override {
    const auto t0 = std::chrono::steady_clock::now();
    double z[kV], next[kX];
    for (int k = 0; k < intervals_; ++k) {
      localVariables(x, k, z);
      D::value(spec_.model, z, next);
      const double* x1 = x + stateIndex(k + 1);
      for (int j = 0; j < kX; ++j) g[k * kX + j] = x1[j] - next[j];
    }
    int r = intervals_ * kX;
    for (int k = 0; k < intervals_; ++k, r += kC) spec_.model.pathConstraints(x + inputIndex(k), g + r);
    for (int s = 0; s < segments_; ++s, ++r) g[r] = waypointGap(x, s);
    for (int k = 1; k < intervals_; ++k)
      for (const KeepOut& o : spec_.keep_outs) g[r++] = keepOutValue(o, x + stateIndex(k) + Model::kPosition);
    times_.value_s += seconds(t0);
    return true;
  }

  bool eval_jac_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Index, Ipopt::Index* row,
                  Ipopt::Index* col, Ipopt::Number* values) override {
    int e = 0;
    if (values == nullptr) {
      for (int k = 0; k < intervals_; ++k) {
        const int r0 = k * kX;
        for (int j = 0; j < kX; ++j, ++e) {  // + x_{k+1}
          row[e] = r0 + j;
          col[e] = stateIndex(k + 1) + j;
        }
        for (int j = 0; j < kX; ++j) {  // - dF/d(x_k, u_k), - dF/dh
          for (int c = 0; c < kZ; ++c, ++e) {
            row[e] = r0 + j;
            col[e] = stateIndex(k) + c;
          }
          row[e] = r0 + j;
          col[e] = stepIndex(segmentOf(k));
          ++e;
        }
      }
      int r = intervals_ * kX;
      for (int k = 0; k < intervals_; ++k)
        for (int c = 0; c < kC; ++c, ++r)
          for (int j = 0; j < kU; ++j, ++e) {
            row[e] = r;
            col[e] = inputIndex(k) + j;
          }
      for (int s = 0; s < segments_; ++s, ++r)
        for (int j = 0; j < 3; ++j, ++e) {
          row[e] = r;
          col[e] = stateIndex(endNode(s)) + Model::kPosition + j;
        }
      for (int k = 1; k < intervals_; ++k)
        for (size_t o = 0; o < spec_.keep_outs.size(); ++o, ++r)
          for (int j = 0; j < 3; ++j, ++e) {
            row[e] = r;
            col[e] = stateIndex(k) + Model::kPosition + j;
          }
      return true;
    }
    const auto t0 = std::chrono::steady_clock::now();
    double z[kV], next[kX], jac[kX * kV];
    for (int k = 0; k < intervals_; ++k) {
      localVariables(x, k, z);
      D::jacobian(spec_.model, z, next, jac);
      for (int j = 0; j < kX; ++j) values[e++] = 1.0;
      for (int j = 0; j < kX; ++j)
        for (int c = 0; c < kV; ++c) values[e++] = -jac[j * kV + c];
    }
    double c_value[kC > 0 ? kC : 1], c_jac[kC > 0 ? kC * kU : 1];
    for (int k = 0; k < intervals_; ++k) {
      D::pathJacobian(spec_.model, x + inputIndex(k), c_value, c_jac);
      for (int c = 0; c < kC * kU; ++c) values[e++] = c_jac[c];
    }
    for (int s = 0; s < segments_; ++s) {
      const double* p = x + stateIndex(endNode(s)) + Model::kPosition;
      for (int j = 0; j < 3; ++j) values[e++] = 2.0 * (p[j] - spec_.waypoints[s][j]);
    }
    for (int k = 1; k < intervals_; ++k)
      for (const KeepOut& o : spec_.keep_outs) {
        keepOutValue(o, x + stateIndex(k) + Model::kPosition, values + e);
        e += 3;
      }
    times_.jacobian_s += seconds(t0);
    return true;
  }

  bool eval_h(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number, Ipopt::Index, const Ipopt::Number* lambda,
              bool, Ipopt::Index nele, Ipopt::Index* row, Ipopt::Index* col, Ipopt::Number* values) override {
    // Per interval: the lower triangle of the (x_k, u_k) block, then the row of h_s against it;
    // then (h_s, h_s) per segment; then the end node's position diagonal.
    int e = 0;
    if (values == nullptr) {
      for (int k = 0; k < intervals_; ++k) {
        const int i0 = stateIndex(k);
        for (int a = 0; a < kZ; ++a)
          for (int b = 0; b <= a; ++b, ++e) {
            row[e] = i0 + a;
            col[e] = i0 + b;
          }
        for (int b = 0; b < kZ; ++b, ++e) {
          row[e] = stepIndex(segmentOf(k));
          col[e] = i0 + b;
        }
      }
      for (int s = 0; s < segments_; ++s, ++e) row[e] = col[e] = stepIndex(s);
      for (int j = 0; j < 3; ++j, ++e) row[e] = col[e] = stateIndex(intervals_) + Model::kPosition + j;
      return e == nele;
    }
    const auto t0 = std::chrono::steady_clock::now();
    std::fill(values, values + nele, 0.0);
    const int h_block = intervals_ * (kZ * (kZ + 1) / 2 + kZ);
    double z[kV], weight[kX], hess[kV * kV], path_hess[kU * kU];
    for (int k = 0; k < intervals_; ++k) {
      localVariables(x, k, z);
      for (int j = 0; j < kX; ++j) weight[j] = -lambda[k * kX + j];  // g = x_{k+1} - F
      D::weightedHessian(spec_.model, z, weight, hess);
      if constexpr (kC > 0) {
        std::fill(path_hess, path_hess + kU * kU, 0.0);
        D::addPathHessian(spec_.model, x + inputIndex(k), lambda + intervals_ * kX + k * kC, path_hess);
        for (int a = 0; a < kU; ++a)
          for (int b = 0; b < kU; ++b) hess[(kX + a) * kV + kX + b] += path_hess[a * kU + b];
      }
      const int wp_segment = waypointEndingAt(k);
      if (wp_segment >= 0)
        for (int j = 0; j < 3; ++j)
          hess[(Model::kPosition + j) * kV + Model::kPosition + j] += 2.0 * lambda[waypointRow(wp_segment)];
      if (k > 0 && !spec_.keep_outs.empty())
        addKeepOutHessian(x + stateIndex(k) + Model::kPosition, lambda + keepOutRow(k, 0), hess);
      int base = k * (kZ * (kZ + 1) / 2 + kZ);
      for (int a = 0; a < kZ; ++a)
        for (int b = 0; b <= a; ++b) values[base++] = hess[a * kV + b];
      for (int b = 0; b < kZ; ++b) values[base++] = hess[(kV - 1) * kV + b];
      values[h_block + segmentOf(k)] += hess[kV * kV - 1];
    }
    const double end_weight = 2.0 * lambda[waypointRow(segments_ - 1)];
    for (int j = 0; j < 3; ++j) values[h_block + segments_ + j] = end_weight;
    times_.hessian_s += seconds(t0);
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* x, const Ipopt::Number*,
                         const Ipopt::Number*, Ipopt::Index, const Ipopt::Number*, const Ipopt::Number*, Ipopt::Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    status_ = status;
    solution_.assign(x, x + n);
  }

 private:
  int endNode(int segment) const { return (segment + 1) * spec_.nodes_per_segment; }
  int waypointRow(int segment) const { return intervals_ * (kX + kC) + segment; }
  int keepOutRows() const { return (intervals_ - 1) * static_cast<int>(spec_.keep_outs.size()); }
  /// The row of obstacle o at interior node k (1 .. K-1).
  int keepOutRow(int k, int o) const {
    return waypointRow(segments_) + (k - 1) * static_cast<int>(spec_.keep_outs.size()) + o;
  }
  /// Adds sum_o lambda_o d2g_o/dp2 at node position p to an interval's (x, u, h) Hessian.
  void addKeepOutHessian(const double* p, const double* lambda, double* hess) const {
    double gradient[3], d2[9];
    for (size_t o = 0; o < spec_.keep_outs.size(); ++o) {
      keepOutValue(spec_.keep_outs[o], p, gradient, d2);
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b)
          hess[(Model::kPosition + a) * kV + Model::kPosition + b] += lambda[o] * d2[a * 3 + b];
    }
  }
  /// The segment whose end node starts interval k (k > 0), or -1.
  int waypointEndingAt(int k) const {
    return k > 0 && k % spec_.nodes_per_segment == 0 ? k / spec_.nodes_per_segment - 1 : -1;
  }
  double waypointGap(const double* x, int s) const {
    const double* p = x + stateIndex(endNode(s)) + Model::kPosition;
    double d = 0.0;
    for (int j = 0; j < 3; ++j) d += (p[j] - spec_.waypoints[s][j]) * (p[j] - spec_.waypoints[s][j]);
    return d;
  }
  void localVariables(const double* x, int k, double* z) const {
    std::memcpy(z, x + stateIndex(k), sizeof(double) * kZ);
    z[kZ] = x[stepIndex(segmentOf(k))];
  }
  static double seconds(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }

  ShootingSpec<Model> spec_;
  int segments_, intervals_;
  std::vector<double> solution_;
  Ipopt::SolverReturn status_ = Ipopt::UNASSIGNED;
  EvaluationTimes times_;
};

}  // namespace mppi::trajopt
