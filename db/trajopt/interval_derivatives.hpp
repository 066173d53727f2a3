#pragma once
// Exact derivatives of one shooting interval by forward-mode automatic differentiation
// (Eigen's AutoDiffScalar, unsupported/Eigen/AutoDiff): the model's templated step() is run on
// dual numbers, first order for the constraint Jacobian and nested (forward over forward) for
// the Hessian of the Lagrangian. z = (x, u, h) is the interval's local variable vector.
#include <algorithm>

#include <Eigen/Core>
#include <unsupported/Eigen/AutoDiff>

namespace mppi::trajopt {

template <class Model>
struct IntervalDerivatives {
  static constexpr int kStates = Model::kStates;
  static constexpr int kInputs = Model::kInputs;
  static constexpr int kPath = Model::kPathConstraints;
  static constexpr int kVars = kStates + kInputs + 1;

  using Gradient = Eigen::Matrix<double, kVars, 1>;
  using Jet = Eigen::AutoDiffScalar<Gradient>;
  using InputGradient = Eigen::Matrix<double, kInputs, 1>;
  using InputJet = Eigen::AutoDiffScalar<InputGradient>;
  using InputJet2 = Eigen::AutoDiffScalar<Eigen::Matrix<InputJet, kInputs, 1>>;

  /// x_{k+1} = F(z).
  static void value(const Model& model, const double* z, double* next) {
    model.step(z, z + kStates, z[kStates + kInputs], next);
  }

  /// F(z) and its Jacobian, row-major kStates x kVars.
  static void jacobian(const Model& model, const double* z, double* next, double* jac) {
    Jet v[kVars];
    for (int i = 0; i < kVars; ++i) v[i] = Jet(z[i], kVars, i);
    Jet out[kStates];
    model.step(v, v + kStates, v[kStates + kInputs], out);
    for (int r = 0; r < kStates; ++r) {
      next[r] = out[r].value();
      for (int c = 0; c < kVars; ++c) jac[r * kVars + c] = out[r].derivatives()(c);
    }
  }

  /// Hessian (full, row-major kVars x kVars) of sum_r weight[r] F_r(z). Only the model's
  /// Model::kCurved variables go through the nested (second-order) dual numbers, the others
  /// enter F affinely; what couples them to the curved ones the model adds in closed form
  /// (Model::addAffineCrossTerms). For the quadrotor that is 12 of 18 variables, half the cost.
  static void weightedHessian(const Model& model, const double* z, const double* weight, double* hess) {
    constexpr int kCurved = static_cast<int>(Model::kCurved.size());
    using Inner = Eigen::AutoDiffScalar<Eigen::Matrix<double, kCurved, 1>>;
    using Outer = Eigen::AutoDiffScalar<Eigen::Matrix<Inner, kCurved, 1>>;
    Outer v[kVars];
    for (int i = 0; i < kVars; ++i) {
      v[i].value() = Inner(z[i], Eigen::Matrix<double, kCurved, 1>::Zero());
      v[i].derivatives() = Eigen::Matrix<Inner, kCurved, 1>::Zero();
    }
    for (int a = 0; a < kCurved; ++a) {
      const int i = Model::kCurved[a];
      v[i].value() = Inner(z[i], kCurved, a);
      v[i].derivatives()(a) = Inner(1.0, Eigen::Matrix<double, kCurved, 1>::Zero());
    }
    Outer out[kStates];
    model.step(v, v + kStates, v[kStates + kInputs], out);
    Outer sum = weight[0] * out[0];
    for (int r = 1; r < kStates; ++r) sum += weight[r] * out[r];
    std::fill(hess, hess + kVars * kVars, 0.0);
    for (int a = 0; a < kCurved; ++a)
      for (int b = 0; b < kCurved; ++b)
        hess[Model::kCurved[a] * kVars + Model::kCurved[b]] = sum.derivatives()(a).derivatives()(b);
    model.addAffineCrossTerms(z, weight, hess);
  }

  /// Path constraints c(u) and their Jacobian, row-major kPath x kInputs.
  static void pathJacobian(const Model& model, const double* u, double* c, double* jac) {
    if constexpr (kPath > 0) {
      InputJet v[kInputs];
      for (int i = 0; i < kInputs; ++i) v[i] = InputJet(u[i], kInputs, i);
      InputJet out[kPath];
      model.pathConstraints(v, out);
      for (int r = 0; r < kPath; ++r) {
        c[r] = out[r].value();
        for (int i = 0; i < kInputs; ++i) jac[r * kInputs + i] = out[r].derivatives()(i);
      }
    }
  }

  /// Hessian (full kInputs x kInputs) of sum_r weight[r] c_r(u), added to `hess`.
  static void addPathHessian(const Model& model, const double* u, const double* weight, double* hess) {
    if constexpr (kPath > 0) {
      InputJet2 v[kInputs];
      for (int i = 0; i < kInputs; ++i) {
        v[i].value() = InputJet(u[i], kInputs, i);
        v[i].derivatives() = Eigen::Matrix<InputJet, kInputs, 1>::Zero();
        v[i].derivatives()(i) = InputJet(1.0, InputGradient::Zero());
      }
      InputJet2 out[kPath];
      model.pathConstraints(v, out);
      for (int r = 0; r < kPath; ++r)
        for (int a = 0; a < kInputs; ++a)
          for (int b = 0; b < kInputs; ++b) hess[a * kInputs + b] += weight[r] * out[r].derivatives()(a).derivatives()(b);
    }
  }
};

}  // namespace mppi::trajopt
