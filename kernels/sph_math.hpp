// Per-particle SPH math (Mueller et al. 2003), shared by the CPU loops and the CUDA kernels.
// Only + - * / and sqrt, in a fixed order, so a reproducible GPU build equals the CPU bit for bit.
#pragma once
#include <cmath>
#include <cstdint>

#include "hd.hpp"
#include "particle_code.hpp"
#include "particle_fields.hpp"
#include "particle_state.hpp"
#include "sph_params.hpp"

namespace ngrid {

// Density: the unnormalised poly6 sum over neighbours (self included) in stencil order.
struct DensityAccumulator {
  float sum = 0.0f;
  NGRID_HD void add(const Vec4& pi, const Vec4& pj, const SphParams& p) {
    const float dx = pi.x - pj.x, dy = pi.y - pj.y, dz = pi.z - pj.z;
    const float r2 = dx * dx + dy * dy + dz * dz;
    if (r2 < p.h2) {
      const float q = p.h2 - r2;
      sum += q * q * q;
    }
  }
  NGRID_HD float density(const SphParams& p) const { return p.poly6 * sum; }
};

NGRID_HD float pressureOf(float rho, const SphParams& p) {
  const float pr = p.stiffness * (rho - p.rho0);
  return (p.clampNegativePressure && pr < 0.0f) ? 0.0f : pr;
}

// Acceleration from pressure (spiky gradient) and viscosity (Laplacian), symmetric pair form:
//   a_i = sum_j m (p_i + p_j) / (2 rho_i rho_j) * spiky (h - r)^2 d / r
//       + sum_j mu m (v_j - v_i) / (rho_i rho_j) * viscLap (h - r)
// (pressureCoef = m spiky / 2, viscosityCoef = mu m viscLap, from SphParams)
// so that m a_i from j is exactly minus m a_j from i.
struct ForceAccumulator {
  float ax = 0.0f, ay = 0.0f, az = 0.0f;
  NGRID_HD void add(const Vec4& pi, const Vec4& vi, const Vec4& pj, const Vec4& vj, const SphParams& p) {
    const float dx = pi.x - pj.x, dy = pi.y - pj.y, dz = pi.z - pj.z;
    const float r2 = dx * dx + dy * dy + dz * dz;
    if (r2 < p.h2 && r2 > 0.0f) {
      // One division per pair: 1 / (r rho_i rho_j) serves both terms (the viscous one times r).
      const float r = sqrtf(r2);
      const float hr = p.h - r;
      const float inv = 1.0f / (r * (stateDensity(vi) * stateDensity(vj)));
      const float sp = p.pressureCoef * (statePressure(pi) + statePressure(pj)) * hr * hr * inv;
      const float sv = p.viscosityCoef * hr * r * inv;
      ax += sp * dx + sv * (vj.x - vi.x);
      ay += sp * dy + sv * (vj.y - vi.y);
      az += sp * dz + sv * (vj.z - vi.z);
    }
  }
};

// The walls' repulsive layer: inside wallRange of a wall a particle is pushed back in proportion
// to its depth into the layer, and its normal velocity is damped. It carries the fluid's weight
// smoothly, where reflection alone would support it by a rain of bounces that never settles.
NGRID_HD void wallAcceleration(const float x[3], const float v[3], float a[3], const SphParams& p) {
  for (int ax = 0; ax < 3; ++ax) {
    const float dlo = x[ax] - p.lo[ax];
    if (dlo < p.wallRange) {
      a[ax] += p.wallStiffness * (1.0f - dlo / p.wallRange);
      if (v[ax] < 0.0f) a[ax] -= p.wallDamping * v[ax];
    }
    const float dhi = p.hi[ax] - x[ax];
    if (dhi < p.wallRange) {
      a[ax] -= p.wallStiffness * (1.0f - dhi / p.wallRange);
      if (v[ax] > 0.0f) a[ax] -= p.wallDamping * v[ax];
    }
  }
}

// Semi-implicit Euler and the box walls: a particle that crosses a wall is mirrored back inside by
// d times its overshoot and its normal velocity is reflected with damping d. (Clamping to the wall
// would stack particles on one exact coordinate, and such ties split neighbours across grid lines.)
NGRID_HD void integrateParticle(Vec4& pos, Vec4& vel, float ax, float ay, float az, const SphParams& p) {
  const float x0[3] = {pos.x, pos.y, pos.z}, v0[3] = {vel.x, vel.y, vel.z};
  float a[3] = {ax + p.gravity[0], ay + p.gravity[1], az + p.gravity[2]};
  wallAcceleration(x0, v0, a, p);
  float v[3] = {vel.x + p.dt * a[0], vel.y + p.dt * a[1], vel.z + p.dt * a[2]};
  float x[3] = {pos.x + p.dt * v[0], pos.y + p.dt * v[1], pos.z + p.dt * v[2]};
  for (int a = 0; a < 3; ++a) {
    if (x[a] < p.lo[a]) {
      x[a] = p.lo[a] + p.damping * (p.lo[a] - x[a]);
      if (x[a] > p.hi[a]) x[a] = p.hi[a];
      if (v[a] < 0.0f) v[a] = -p.damping * v[a];
    } else if (x[a] > p.hi[a]) {
      x[a] = p.hi[a] - p.damping * (x[a] - p.hi[a]);
      if (x[a] < p.lo[a]) x[a] = p.lo[a];
      if (v[a] > 0.0f) v[a] = -p.damping * v[a];
    }
  }
  pos.x = x[0];
  pos.y = x[1];
  pos.z = x[2];
  vel.x = v[0];
  vel.y = v[1];
  vel.z = v[2];
}

NGRID_HD bool finite4(const Vec4& a) {
  // x - x is 0 for finite x and NaN for NaN or +-inf; NaN != NaN.
  const float s = (a.x - a.x) + (a.y - a.y) + (a.z - a.z) + (a.w - a.w);
  return s == 0.0f;
}

}  // namespace ngrid
