#pragma once
// Small fixed-size math shared by host and device: 3-vectors and unit quaternions.
// Quaternions are (w, x, y, z), Hamilton convention, world-from-body.
#include <cmath>

#include "core/host_device.hpp"

namespace mppi::core {

/// Keeps a scalar argument out of template deduction, so `0.5 * v` works for any scalar type.
template <class T>
struct NonDeduced {
  using type = T;
};

// The vector and quaternion math is templated on the scalar: float on the CPU and GPU rollouts,
// double and automatic-differentiation scalars in the time-optimal solver (db/trajopt), so the
// physics is written once for all of them.
template <class T>
struct Vec3T {
  T x = T(0), y = T(0), z = T(0);
};
using Vec3 = Vec3T<float>;

MPPI_HD float squareRoot(float v) { return sqrtf(v); }
inline double squareRoot(double v) { return std::sqrt(v); }
/// Other scalars (automatic differentiation) find their sqrt by argument-dependent lookup.
template <class T>
T squareRoot(const T& v) {
  using std::sqrt;
  return sqrt(v);
}

template <class T>
MPPI_HD Vec3T<T> operator+(const Vec3T<T>& a, const Vec3T<T>& b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
template <class T>
MPPI_HD Vec3T<T> operator-(const Vec3T<T>& a, const Vec3T<T>& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
template <class T>
MPPI_HD Vec3T<T> operator*(typename NonDeduced<T>::type s, const Vec3T<T>& a) {
  return {s * a.x, s * a.y, s * a.z};
}
template <class T>
MPPI_HD T dot(const Vec3T<T>& a, const Vec3T<T>& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
template <class T>
MPPI_HD T squaredNorm(const Vec3T<T>& a) {
  return dot(a, a);
}
template <class T>
MPPI_HD T norm(const Vec3T<T>& a) {
  return squareRoot(dot(a, a));
}
template <class T>
MPPI_HD Vec3T<T> cross(const Vec3T<T>& a, const Vec3T<T>& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
/// Component-wise product, used for diagonal inertia and diagonal weights.
template <class T>
MPPI_HD Vec3T<T> hadamard(const Vec3T<T>& a, const Vec3T<T>& b) {
  return {a.x * b.x, a.y * b.y, a.z * b.z};
}

template <class T>
struct QuatT {
  T w = T(1), x = T(0), y = T(0), z = T(0);
};
using Quat = QuatT<float>;

template <class T>
MPPI_HD QuatT<T> operator+(const QuatT<T>& a, const QuatT<T>& b) {
  return {a.w + b.w, a.x + b.x, a.y + b.y, a.z + b.z};
}
template <class T>
MPPI_HD QuatT<T> operator*(typename NonDeduced<T>::type s, const QuatT<T>& a) {
  return {s * a.w, s * a.x, s * a.y, s * a.z};
}
template <class T>
MPPI_HD T dot(const QuatT<T>& a, const QuatT<T>& b) {
  return a.w * b.w + a.x * b.x + a.y * b.y + a.z * b.z;
}

/// Hamilton product a (x) b.
template <class T>
MPPI_HD QuatT<T> multiply(const QuatT<T>& a, const QuatT<T>& b) {
  return {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
          a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}

template <class T>
MPPI_HD QuatT<T> normalized(const QuatT<T>& q) {
  const T inv = T(1) / squareRoot(dot(q, q));
  return inv * q;
}

/// R(q) e_z: the body z axis in the world frame (third column of the rotation matrix).
template <class T>
MPPI_HD Vec3T<T> bodyZAxis(const QuatT<T>& q) {
  return {T(2) * (q.x * q.z + q.w * q.y), T(2) * (q.y * q.z - q.w * q.x), T(1) - T(2) * (q.x * q.x + q.y * q.y)};
}

/// R(q) v: rotate a body-frame vector into the world frame.
template <class T>
MPPI_HD Vec3T<T> rotate(const QuatT<T>& q, const Vec3T<T>& v) {
  const Vec3T<T> u{q.x, q.y, q.z};
  const Vec3T<T> t = T(2) * cross(u, v);
  return v + q.w * t + cross(u, t);
}

/// A vector or quaternion in another scalar type (float model constants inside templated
/// physics; the solver's double results stored as float).
template <class T, class S>
MPPI_HD Vec3T<T> castVec(const Vec3T<S>& v) {
  return {T(v.x), T(v.y), T(v.z)};
}
template <class T, class S>
MPPI_HD QuatT<T> castQuat(const QuatT<S>& q) {
  return {T(q.w), T(q.x), T(q.y), T(q.z)};
}

/// Rotation about the world z axis by yaw [rad].
MPPI_HD Quat yawQuat(float yaw) { return {cosf(0.5f * yaw), 0.0f, 0.0f, sinf(0.5f * yaw)}; }

/// The rotation about world z closest to q (its swing removed; the swing-twist split about z):
/// the level attitude that keeps q's heading. Identity when q is a pure 180-degree tilt.
MPPI_HD Quat yawOnly(const Quat& q) {
  const float n = sqrtf(q.w * q.w + q.z * q.z);
  if (n < 1e-6f) return {1.0f, 0.0f, 0.0f, 0.0f};
  return {q.w / n, 0.0f, 0.0f, q.z / n};
}

// Eq. 4.7: d_q(q1, q2) = 1 - <q1, q2>^2, zero for q and -q (same rotation), 1 at 180 degrees.
MPPI_HD float quaternionDistance(Quat a, Quat b) {
  const float d = dot(a, b);
  return 1.0f - d * d;
}

/// fminf(fmaxf(v, lo), hi) for every input (a NaN v gives lo), written as comparisons: GCC calls
/// libm for fminf/fmaxf (no x86 instruction has their NaN rule), 16 calls per rollout step, while
/// these become maxss/minss; on the GPU both forms are one FMNMX each.
MPPI_HD float clampf(float v, float lo, float hi) {
  const float above = v > lo ? v : lo;
  return above < hi ? above : hi;
}

}  // namespace mppi::core
