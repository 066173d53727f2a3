#pragma once
// Small fixed-size float math shared by host and device: 3-vectors and unit quaternions.
// Quaternions are (w, x, y, z), Hamilton convention, world-from-body.
#include <cmath>

#include "host_device.hpp"

namespace mppi::core {

struct Vec3 {
  float x = 0.0f, y = 0.0f, z = 0.0f;
};

MPPI_HD Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
MPPI_HD Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
MPPI_HD Vec3 operator*(float s, Vec3 a) { return {s * a.x, s * a.y, s * a.z}; }
MPPI_HD float dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
MPPI_HD float squaredNorm(Vec3 a) { return dot(a, a); }
MPPI_HD float norm(Vec3 a) { return sqrtf(dot(a, a)); }
MPPI_HD Vec3 cross(Vec3 a, Vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
/// Component-wise product, used for diagonal inertia and diagonal weights.
MPPI_HD Vec3 hadamard(Vec3 a, Vec3 b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }

struct Quat {
  float w = 1.0f, x = 0.0f, y = 0.0f, z = 0.0f;
};

MPPI_HD Quat operator+(Quat a, Quat b) { return {a.w + b.w, a.x + b.x, a.y + b.y, a.z + b.z}; }
MPPI_HD Quat operator*(float s, Quat a) { return {s * a.w, s * a.x, s * a.y, s * a.z}; }
MPPI_HD float dot(Quat a, Quat b) { return a.w * b.w + a.x * b.x + a.y * b.y + a.z * b.z; }

/// Hamilton product a (x) b.
MPPI_HD Quat multiply(Quat a, Quat b) {
  return {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
          a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
          a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
          a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}

MPPI_HD Quat normalized(Quat q) {
  const float inv = 1.0f / sqrtf(dot(q, q));
  return inv * q;
}

/// R(q) e_z: the body z axis in the world frame (third column of the rotation matrix).
MPPI_HD Vec3 bodyZAxis(Quat q) {
  return {2.0f * (q.x * q.z + q.w * q.y), 2.0f * (q.y * q.z - q.w * q.x),
          1.0f - 2.0f * (q.x * q.x + q.y * q.y)};
}

/// R(q) v: rotate a body-frame vector into the world frame.
MPPI_HD Vec3 rotate(Quat q, Vec3 v) {
  const Vec3 u{q.x, q.y, q.z};
  const Vec3 t = 2.0f * cross(u, v);
  return v + q.w * t + cross(u, t);
}

/// Rotation about the world z axis by yaw [rad].
MPPI_HD Quat yawQuat(float yaw) { return {cosf(0.5f * yaw), 0.0f, 0.0f, sinf(0.5f * yaw)}; }

// Eq. 4.7: d_q(q1, q2) = 1 - <q1, q2>^2, zero for q and -q (same rotation), 1 at 180 degrees.
MPPI_HD float quaternionDistance(Quat a, Quat b) {
  const float d = dot(a, b);
  return 1.0f - d * d;
}

MPPI_HD float clampf(float v, float lo, float hi) { return fminf(fmaxf(v, lo), hi); }

}  // namespace mppi::core
