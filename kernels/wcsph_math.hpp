// Weakly compressible SPH of the class DualSPHysics validates (physics.model = "wcsph"), per
// particle, shared by the CPU loops and the CUDA kernels. Only + - * / and sqrt, in a fixed order,
// so that the reproducible GPU build equals the CPU bit for bit.
//
// The formulation (README "Physics"; the references are the papers the terms come from):
//   kernel      Wendland C2 (Wendland 1995), support 2h, or the cubic spline (Monaghan & Lattanzio
//               1985) with Monaghan's (2000) tensile correction; h = coefh sqrt(3) dp.
//   momentum    dv_a/dt = -sum_b m (p_a + p_b) / (rho_a rho_b) grad_a W_ab + viscous term + g
//   viscosity   artificial (Monaghan 1992): Pi_ab = -alpha c0 mu_ab / rho_ab for v_ab . r_ab < 0,
//               mu_ab = h v_ab . r_ab / (r_ab^2 + eta^2), eta^2 = 0.01 h^2;
//               or laminar (Lo & Shao 2002): 4 nu (r_ab . grad_a W_ab) v_ab / ((r^2 + eta^2)(rho_a + rho_b))
//   continuity  drho_a/dt = sum_b m (v_ab . grad_a W_ab) rho_a / rho_b, plus the density diffusion
//               term of Fourtakas et al. (2019), Comput. Fluids 190: delta 2h c0 sum_b
//               ((rho_b - rho_a) - rho_ab^H) (r_ab . grad_a W_ab) / (r^2 + eta^2) m / rho_b, with the
//               hydrostatic difference rho_ab^H = rho0 ((1 + rho0 g z_ab / B)^(1/7) - 1)
//   state       Tait (Batchelor 1967; Monaghan 1994): p = B ((rho / rho0)^7 - 1), B = c0^2 rho0 / 7
//   boundaries  dynamic boundary particles (Crespo et al. 2007): fixed particles that take part in
//               the continuity equation and the equation of state, their density kept >= rho0
//   time        Verlet with an Euler step every verlet_steps (Monaghan 1989, as DualSPHysics)
// The pair terms follow DualSPHysics 5.4 (JSphGpu_ker.cu: KerInteractionForcesFluidBox,
// KerInteractionForcesBoundBox; JSphGpuSimple_ker.cu: KerComputeStepVerlet), so that the two codes
// can be compared like for like.
#pragma once
#include <cmath>
#include <cstdint>

#include "hd.hpp"
#include "particle_code.hpp"
#include "particle_fields.hpp"
#include "particle_state.hpp"
#include "sph_params.hpp"

namespace ngrid {

// Pairs closer than this are skipped (a particle and itself, or two that coincide).
constexpr float kMinPairDistance2 = 1e-18f;

// The pair terms' test of a separation: closer than the support and not coincident (a NaN fails it).
NGRID_HD bool withinPairTerms(float r2, const SphParams& p) { return r2 < p.h2 && !(r2 < kMinPairDistance2); }

// The pair terms' own test (WcsphAccumulator::addFluid, addBoundary): whether neighbour b counts for
// particle a (a fluid particle with any real particle, a boundary particle with fluid), closer than
// the support and not coincident. For the searches' tests and diagnostics.
NGRID_HD bool pairTermsCount(const Vec4& pa, std::uint32_t ida, const Vec4& pb, std::uint32_t idb, const SphParams& p) {
  if (isFiller(ida, p)) return false;
  if (isFluid(ida, p) ? isFiller(idb, p) : !isFluid(idb, p)) return false;
  const float dx = pa.x - pb.x, dy = pa.y - pb.y, dz = pa.z - pb.z;
  return withinPairTerms(dx * dx + dy * dy + dz * dz, p);
}

// The kernel's gradient as a factor of the separation: grad_a W_ab = fac (r_a - r_b). Both kernel
// functions hold within the support (r^2 < h2) only; the callers test that first.
NGRID_HD float kernelGradFactorAt(float r, float q, const SphParams& p) {
  if (p.kernel == kKernelWendland) {
    const float w = 1.0f - 0.5f * q;
    return p.wendlandB * (w * w * w);
  }
  // Both sides, then a select: a warp whose lanes straddle q = 1 runs one path (the same bits).
  const float w = 2.0f - q;
  const float outer = p.cubicC2 * (w * w), inner = p.cubicC1 * q + p.cubicD1 * (q * q);
  return (q > 1.0f ? outer : inner) / r;
}
NGRID_HD float kernelGradFactor(float r2, const SphParams& p) {
  const float r = sqrtf(r2);
  return kernelGradFactorAt(r, r * p.invKh, p);
}

// The kernel's shape at q = r / h, scaled by its normalisation: Wendland's `wendland`, the cubic's
// `cubicA2` (q <= 1) and `cubicA24` (q > 1); the 3D and 2D kernels differ in these constants only.
NGRID_HD float kernelShape(float q, float wendland, float cubicA2, float cubicA24, const SphParams& p) {
  if (p.kernel == kKernelWendland) {
    const float w = 1.0f - 0.5f * q;
    const float w2 = w * w;
    return wendland * (w2 * w2) * (2.0f * q + 1.0f);
  }
  const float w = 2.0f - q;  // both sides and a select, as kernelGradFactorAt
  const float outer = cubicA24 * (w * w * w), inner = cubicA2 * (1.0f + (0.75f * q - 1.5f) * (q * q));
  return q > 1.0f ? outer : inner;
}

// The kernel itself, W(r) (the cubic's tensile correction and the probes need it).
NGRID_HD float kernelValue(float r2, const SphParams& p) {
  return kernelShape(sqrtf(r2) * p.invKh, p.wendlandA, p.cubicA2, p.cubicA24, p);
}

// Tait: p = B ((rho / rho0)^7 - 1), gamma = 7 by repeated multiplication.
NGRID_HD float taitPressure(float rho, const SphParams& p) {
  const float r = rho * p.invRho0;
  const float r2 = r * r, r3 = r2 * r;
  const float r7 = r3 * r3 * r;
  return p.taitB * (r7 - 1.0f);
}

// rho0 ((1 + t)^(1/7) - 1) for the small t = rho0 g dz / B of two neighbours (|t| < 1e-2 in any scene
// whose sound speed is ten times the flow's): the series to t^4, error below t^5 / 10, far under a
// float's precision; written as t (1/7 + t (...)) so that nothing cancels.
NGRID_HD float hydrostaticDensityDifference(float t, const SphParams& p) {
  const float s = t * (1.0f / 7.0f + t * (-3.0f / 49.0f + t * (13.0f / 343.0f + t * (-65.0f / 2401.0f))));
  return p.rho0 * s;
}

// The sums of one particle's interaction with its neighbours.
struct WcsphAccumulator {
  float ax = 0.0f, ay = 0.0f, az = 0.0f;  // acceleration from pressure and viscosity (no gravity)
  float ar = 0.0f;                        // density rate from the continuity equation
  float diffusion = 0.0f;                 // density rate from the diffusion term
  bool diffusionOff = false;              // Fourtakas near walls: a boundary neighbour turns it off
  float visc = 0.0f;                      // max over pairs of v_ab . r_ab / (r^2 + eta^2), for dt
  float tensileA = 0.0f;                  // the cubic's tensile term of a, computed at its first pair
  bool tensileReady = false;

  // The cubic's tensile term of a fluid particle a before its first pair (else computed there): the
  // same value, without a test at every pair (the warp kernels).
  NGRID_HD void prime(const Vec4& pa, const Vec4& va, const SphParams& p) {
    if (p.kernel == kKernelCubic) {
      tensileA = tensileTerm(statePressure(pa), stateDensity(va));
      tensileReady = true;
    }
  }

  // A fluid particle a (position pa with its pressure, velocity va with its density) and one
  // neighbour b of id idb.
  NGRID_HD void addFluid(const Vec4& pa, const Vec4& va, const Vec4& pb, const Vec4& vb, std::uint32_t idb,
                         const SphParams& p) {
    if (isFiller(idb, p)) return;  // a filler or a void cell (src/void_cells.hpp): no particle
    addFluidPair(pa, va, pb, vb, isBoundary(idb, p), p);
  }

  // The same for a neighbour b known to be a particle, a boundary one if bBoundary (the pair list's
  // entries say which, kernels/pair_list.hpp).
  NGRID_HD void addFluidPair(const Vec4& pa, const Vec4& va, const Vec4& pb, const Vec4& vb, bool bBoundary,
                             const SphParams& p) {
    const float dx = pa.x - pb.x, dy = pa.y - pb.y, dz = pa.z - pb.z;
    const float r2 = dx * dx + dy * dy + dz * dz;
    if (!withinPairTerms(r2, p)) return;
    // r and q once for the gradient and the cubic's tensile correction (the same operations as
    // kernelGradFactor and kernelValue, so the same bits).
    const float r = sqrtf(r2), q = r * p.invKh;
    const float fac = kernelGradFactorAt(r, q, p);
    const float fx = fac * dx, fy = fac * dy, fz = fac * dz;
    const float rhoA = stateDensity(va), rhoB = stateDensity(vb), invRhoB = 1.0f / rhoB;
    // Momentum: pressure.
    float prs = (statePressure(pa) + statePressure(pb)) * (invRhoB / rhoA);
    if (p.kernel == kKernelCubic) {
      if (!tensileReady) {  // a's own term, once per particle
        tensileA = tensileTerm(statePressure(pa), rhoA);
        tensileReady = true;
      }
      prs += cubicTensileAt(q, tensileA, statePressure(pb), rhoB, p);
    }
    const float mp = -p.mass * prs;
    ax += mp * fx;
    ay += mp * fy;
    az += mp * fz;
    // Continuity.
    const float dvx = va.x - vb.x, dvy = va.y - vb.y, dvz = va.z - vb.z;
    ar += p.mass * (dvx * fx + dvy * fy + dvz * fz) * (rhoA * invRhoB);
    // Viscosity.
    const float invR2e = 1.0f / (r2 + p.eta2);
    const float dot = dx * dvx + dy * dvy + dz * dvz;
    const float dotR2 = dot * invR2e;
    if (dotR2 > visc) visc = dotR2;
    if (p.viscosityModel == kViscosityArtificial) {
      if (dot < 0.0f) {
        const float pv = (-p.alphaC0 * (p.kh * dotR2) * (2.0f / (rhoA + rhoB))) * p.mass;
        ax -= pv * fx;
        ay -= pv * fy;
        az -= pv * fz;
      }
    } else {
      const float t = p.mass * (p.laminar4Nu * invR2e / (rhoA + rhoB)) * (dx * fx + dy * fy + dz * fz);
      ax += t * dvx;
      ay += t * dvy;
      az += t * dvz;
    }
    // Density diffusion (Fourtakas et al. 2019).
    if (p.diffusionTerm != kDiffusionNone) {
      if (bBoundary) {
        if (p.diffusionTerm == kDiffusionFourtakas) diffusionOff = true;
      } else {
        const float drhoH = hydrostaticDensityDifference(p.diffusionGz * dz, p);
        const float k = p.diffusionKhC0 * ((rhoB - rhoA) - drhoH) * invR2e;
        diffusion -= k * (dx * fx + dy * fy + dz * fz) * (p.mass * invRhoB);
      }
    }
  }

  // A boundary particle a and one neighbour b: only fluid neighbours count (the continuity
  // equation; the velocity term of two fixed particles is zero).
  NGRID_HD void addBoundary(const Vec4& pa, const Vec4& va, const Vec4& pb, const Vec4& vb, std::uint32_t idb,
                            const SphParams& p) {
    if (!isFluid(idb, p)) return;  // boundary, filler or void cell
    addBoundaryPair(pa, va, pb, vb, p);
  }

  // The same for a neighbour b known to be a fluid particle.
  NGRID_HD void addBoundaryPair(const Vec4& pa, const Vec4& va, const Vec4& pb, const Vec4& vb, const SphParams& p) {
    const float dx = pa.x - pb.x, dy = pa.y - pb.y, dz = pa.z - pb.z;
    const float r2 = dx * dx + dy * dy + dz * dz;
    if (!withinPairTerms(r2, p)) return;
    const float fac = kernelGradFactor(r2, p);
    const float fx = fac * dx, fy = fac * dy, fz = fac * dz;
    const float dvx = va.x - vb.x, dvy = va.y - vb.y, dvz = va.z - vb.z;
    ar += p.mass * (dvx * fx + dvy * fy + dvz * fz) * (stateDensity(va) / stateDensity(vb));
    const float dotR2 = (dx * dvx + dy * dvy + dz * dvz) / (r2 + p.eta2);
    if (dotR2 > visc) visc = dotR2;
  }

  // Monaghan's (2000) tensile correction of the cubic spline, as DualSPHysics applies it.
  NGRID_HD static float tensileTerm(float pr, float rho) { return (pr / (rho * rho)) * (pr > 0.0f ? 0.01f : -0.2f); }
  NGRID_HD static float cubicTensileAt(float q, float tA, float pB, float rhoB, const SphParams& p) {
    float f = kernelShape(q, p.wendlandA, p.cubicA2, p.cubicA24, p) * p.cubicInvWdp;
    f *= f;
    f *= f;
    return f * (tA + tensileTerm(pB, rhoB));
  }
  NGRID_HD static float cubicTensile(float r2, float pA, float rhoA, float pB, float rhoB, const SphParams& p) {
    return cubicTensileAt(sqrtf(r2) * p.invKh, tensileTerm(pA, rhoA), pB, rhoB, p);
  }

  // The total density rate.
  NGRID_HD float densityRate() const { return diffusionOff ? ar : ar + diffusion; }
};

// What the interaction leaves for the integration, per cell: (ax, ay, az, drho/dt).
NGRID_HD Vec4 interactionResult(const WcsphAccumulator& acc) { return {acc.ax, acc.ay, acc.az, acc.densityRate()}; }

// The maxima of an interaction that choose the variable time step (DualSPHysics' DtVariable).
struct StepMaxima {
  float aceMax2 = 0;  // over fluid particles, |a|^2 of pressure and viscosity (gravity excluded), m^2/s^4
  float viscMax = 0;  // over pairs, v_ab . r_ab / (r_ab^2 + eta^2), 1/s
  float velMax2 = 0;  // over fluid particles, |v|^2, m^2/s^2
  NGRID_HD void fluid(float ace2, float vel2) {
    if (ace2 > aceMax2) aceMax2 = ace2;
    if (vel2 > velMax2) velMax2 = vel2;
  }
  NGRID_HD void pair(float visc) {
    if (visc > viscMax) viscMax = visc;
  }
  NGRID_HD void merge(const StepMaxima& o) {
    fluid(o.aceMax2, o.velMax2);
    pair(o.viscMax);
  }
};

// The time step's coefficients, computed once on the host (double) for every particle.
struct VerletStep {
  float dt = 0;       // s
  float dtHalf2 = 0;  // dt^2 / 2
  float dtRate = 0;   // 2 dt on a Verlet step, dt on an Euler step
  int euler = 0;      // 1: v^{n+1} = v^n + dt a (and the density likewise), else from v^{n-1}
};

// Verlet (Euler every verlet_steps) for one particle: pos/vel (state n, with pressure and density),
// prev (velocity and density of step n-1, becomes those of step n), res (acceleration, density rate).
NGRID_HD void verletParticle(Vec4& pos, Vec4& vel, Vec4& prev, const Vec4& res, std::uint32_t id, const VerletStep& s,
                             const SphParams& p) {
  const Vec4 base = s.euler ? vel : prev;
  float rho = stateDensity(base) + s.dtRate * densityRate(res);
  if (isBoundary(id, p)) {
    // Fixed: DBC's density evolves, never under rho0 (a boundary must not pull fluid in); mDBC's was
    // set from its ghost node before this step's interaction, and stays.
    if (p.boundaryModel == kBoundaryMdbc) rho = stateDensity(vel);
    else if (rho < p.rho0) rho = p.rho0;
    prev = {0.0f, 0.0f, 0.0f, stateDensity(vel)};
    vel = {0.0f, 0.0f, 0.0f, rho};
    statePressure(pos) = taitPressure(rho, p);
    return;
  }
  const float ax = res.x + p.gravity[0], ay = res.y + p.gravity[1], az = res.z + p.gravity[2];
  pos.x += vel.x * s.dt + ax * s.dtHalf2;
  pos.y += vel.y * s.dt + ay * s.dtHalf2;
  pos.z += vel.z * s.dt + az * s.dtHalf2;
  prev = vel;
  vel = {base.x + ax * s.dtRate, base.y + ay * s.dtRate, base.z + az * s.dtRate, rho};
  statePressure(pos) = taitPressure(rho, p);
}

}  // namespace ngrid
