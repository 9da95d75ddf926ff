// Probes (kernels/probe_math.hpp): what one fluid particle adds to a probe's sums, shared by the CPU
// loops and the CUDA kernels (physics.model = "wcsph").
//
//   height    the water depth under (x, y): sum_j V_j W_2D(|r_xy - r_j,xy|), the fluid volume per
//             unit area over the vertical line, with the model's kernel in two dimensions (what a
//             wetted-length gauge reads; DualSPHysics' GaugeSwl finds the surface instead)
//   pressure  Shepard's interpolation at the point: sum_j p_j V_j W(r) / sum_j V_j W(r), over fluid
//             particles only; the point is dry (0 Pa) when sum_j V_j W(r) < kProbeDryKernelSum
// V_j = m / rho_j. Sums are taken in double: a probe adds thousands of small terms.
#pragma once
#include <cstdint>

#include "hd.hpp"
#include "particle_fields.hpp"
#include "particle_state.hpp"
#include "sph_params.hpp"
#include "wcsph_math.hpp"

namespace ngrid {

enum ProbeKind : int { kProbeHeight = 0, kProbePressure = 1 };

struct ProbePoint {
  float x = 0, y = 0, z = 0;
  int kind = kProbeHeight;
};

// A pressure probe whose fluid kernel sum is under this reads 0 Pa: a point in air, or one the front
// has barely reached (a full neighbourhood sums to 1, a wall's half-space to about 0.5).
constexpr double kProbeDryKernelSum = 0.25;

// The kernel in two dimensions, W_2D(r), within the support (r^2 < h2).
NGRID_HD float kernelValue2d(float r2, const SphParams& p) {
  return kernelShape(sqrtf(r2) * p.invKh, p.wendland2dA, p.cubic2dA2, p.cubic2dA24, p);
}

// Adds the particle (position and pressure pj, velocity and density vj, id) to the two sums of a
// probe: height: (depth, 0); pressure: (sum p V W, sum V W).
NGRID_HD void addToProbe(const ProbePoint& pr, const Vec4& pj, const Vec4& vj, std::uint32_t id, const SphParams& p,
                         double& s0, double& s1) {
  if (!isFluid(id, p)) return;
  const float dx = pr.x - pj.x, dy = pr.y - pj.y;
  if (pr.kind == kProbeHeight) {
    const float r2 = dx * dx + dy * dy;
    if (r2 < p.h2) s0 += double(p.mass / stateDensity(vj)) * double(kernelValue2d(r2, p));
    return;
  }
  const float dz = pr.z - pj.z;
  const float r2 = dx * dx + dy * dy + dz * dz;
  if (!(r2 < p.h2)) return;
  const double vw = double(p.mass / stateDensity(vj)) * double(kernelValue(r2, p));
  s0 += vw * double(statePressure(pj));
  s1 += vw;
}

// The probe's reading from its sums over every particle: a depth in m, or a pressure in Pa.
inline double probeReading(const ProbePoint& pr, double s0, double s1) {
  if (pr.kind == kProbeHeight) return s0;
  return s1 < kProbeDryKernelSum ? 0.0 : s0 / s1;
}

}  // namespace ngrid
