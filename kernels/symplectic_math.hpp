// WCSPH's second integrator (physics.integrator = "symplectic"), per particle, for the CPU loops and
// (once it has them) the CUDA kernels: only + - * / in a fixed order, as kernels/wcsph_math.hpp, so
// that a reproducible GPU build can equal the CPU bit for bit.
//
// The symplectic position Verlet scheme of Leimkuhler, Reich and Skeel (1996, "Integration methods
// for molecular dynamics", Mathematical Approaches to Biomolecular Structure and Dynamics, IMA Vol.
// Math. Appl. 82, Springer), as DualSPHysics documents and implements it (JSphCpuSingle::
// ComputeStep_Sym drives JSphCpu::ComputeSymplecticPre and ComputeSymplecticCorr). One step of dt
// is two interactions:
//   predictor  with the rates at n:
//                r^{n+1/2} = r^n + dt/2 v^n,  v^{n+1/2} = v^n + dt/2 a^n,
//                rho^{n+1/2} = rho^n + dt/2 (drho/dt)^n
//   corrector  with the rates at n + 1/2:
//                v^{n+1} = v^n + dt a^{n+1/2},  r^{n+1} = r^n + dt (v^n + v^{n+1}) / 2,
//                rho^{n+1} = rho^n (2 - eps) / (2 + eps),  eps = -(drho/dt)^{n+1/2} / rho^{n+1/2} dt
// Boundary particles never move; their density goes through the same two stages and is kept >= rho0
// (ComputeSymplecticPre and ComputeSymplecticCorr do so for DBC and for mDBC of slip mode Vel0, the
// mDBC that ngrid has; mDBC's next predictor sets it afresh from the ghost node).
//
// What the corrector needs of step n, (v^n, rho^n), the predictor keeps in the particle's memory
// (HostState::prev, which travels with the particle through the sorts and between ranks, as the
// Verlet scheme's does). r^n it does not keep: r^{n+1/2} = r^n + dt/2 v^n, so the corrector's
// position is r^{n+1/2} + dt/2 v^{n+1}, which is DualSPHysics' r^n + dt (v^n + v^{n+1}) / 2 in exact
// arithmetic (float rounding puts them an ulp or so apart) and needs no second memory.
#pragma once
#include <cstddef>
#include <cstdint>

#include "excluded.hpp"
#include "mdbc_math.hpp"
#include "hd.hpp"
#include "particle_fields.hpp"
#include "particle_state.hpp"
#include "sph_math.hpp"
#include "sph_params.hpp"
#include "wcsph_math.hpp"

namespace ngrid {

enum SymplecticPart : int { kSymplecticPredictor = 0, kSymplecticCorrector = 1 };

// One stage of a symplectic step, its coefficients computed once on the host (double) for every
// particle (src/time_step.hpp: symplecticStage).
struct SymplecticStage {
  float dt = 0;      // s: the whole step's
  float dtHalf = 0;  // dt / 2
  int part = kSymplecticPredictor;
};

// The corrector's density: rho^n (2 - eps) / (2 + eps), eps = -(rate / rhoHalf) dt, in the order of
// ComputeSymplecticCorr.
NGRID_HD float symplecticDensity(float rhoN, float rhoHalf, float rate, float dt) {
  const float eps = -(rate / rhoHalf) * dt;
  return rhoN * (2.0f - eps) / (2.0f + eps);
}

// The predictor for one particle: pos/vel the state at n (with pressure and density), res its
// interaction's result (acceleration without gravity, density rate); mem becomes (v^n, rho^n) and
// pos/vel the state at n + 1/2.
NGRID_HD void symplecticPredict(Vec4& pos, Vec4& vel, Vec4& mem, const Vec4& res, std::uint32_t id,
                                const SymplecticStage& s, const SphParams& p) {
  mem = vel;
  float rho = stateDensity(vel) + s.dtHalf * densityRate(res);
  if (isBoundary(id, p)) {
    if (rho < p.rho0) rho = p.rho0;  // a boundary must not pull fluid in
    stateDensity(vel) = rho;
    statePressure(pos) = taitPressure(rho, p);
    return;
  }
  const float ax = res.x + p.gravity[0], ay = res.y + p.gravity[1], az = res.z + p.gravity[2];
  pos.x += vel.x * s.dtHalf;
  pos.y += vel.y * s.dtHalf;
  pos.z += vel.z * s.dtHalf;
  vel = {vel.x + ax * s.dtHalf, vel.y + ay * s.dtHalf, vel.z + az * s.dtHalf, rho};
  statePressure(pos) = taitPressure(rho, p);
}

// The corrector for one particle: pos/vel the state at n + 1/2, mem (v^n, rho^n) from the
// predictor, res the interaction's result at n + 1/2; pos/vel become the state at n + 1.
NGRID_HD void symplecticCorrect(Vec4& pos, Vec4& vel, const Vec4& mem, const Vec4& res, std::uint32_t id,
                                const SymplecticStage& s, const SphParams& p) {
  float rho = symplecticDensity(stateDensity(mem), stateDensity(vel), densityRate(res), s.dt);
  if (isBoundary(id, p)) {
    if (rho < p.rho0) rho = p.rho0;
    vel = {0.0f, 0.0f, 0.0f, rho};
    statePressure(pos) = taitPressure(rho, p);
    return;
  }
  const float ax = res.x + p.gravity[0], ay = res.y + p.gravity[1], az = res.z + p.gravity[2];
  const float vx = mem.x + ax * s.dt, vy = mem.y + ay * s.dt, vz = mem.z + az * s.dt;
  pos.x += vx * s.dtHalf;
  pos.y += vy * s.dtHalf;
  pos.z += vz * s.dtHalf;
  vel = {vx, vy, vz, rho};
  statePressure(pos) = taitPressure(rho, p);
}

// One stage of the particle in cell c of s (its memory in s.prev), in place; returns false if its
// new state is not finite. Fillers and void cells stay as they are; a fluid particle whose corrected
// density is out of range keeps the state it had and is excluded (kernels/excluded.hpp; DualSPHysics
// tests RhopOut in ComputeSymplecticCorr).
// noPen: mDBC's penetration control, each cell's shift (kernels/mdbc_math.hpp), or null; the
// corrector applies it from the step's start, r^n = r^{n+1/2} - dt/2 v^n (DualSPHysics'
// ComputeSymplecticCorr).
NGRID_HD bool symplecticCell(StateView s, const Vec4* res, std::size_t c, const SymplecticStage& st,
                             const SphParams& p, const Vec4* noPen = nullptr) {
  const std::uint32_t id = s.id[c];
  if (isFiller(id, p)) return true;
  Vec4 pos = s.posp[c], vel = s.veld[c], mem = s.prev[c];
  if (st.part == kSymplecticPredictor) {
    symplecticPredict(pos, vel, mem, res[c], id, st, p);
  } else {
    const Vec4 posHalf = pos;
    symplecticCorrect(pos, vel, mem, res[c], id, st, p);
    if (noPen && isFluid(id, p)) {
      const Vec4 posN{posHalf.x - mem.x * st.dtHalf, posHalf.y - mem.y * st.dtHalf, posHalf.z - mem.z * st.dtHalf, posHalf.w};
      applyNoPenetration(pos, vel, posN, mem, noPen[c], st.dt);
    }
    if (isFluid(id, p) && densityOut(stateDensity(vel), p)) {
      s.id[c] = excludedCode(id);
      return true;
    }
  }
  s.posp[c] = pos;
  s.veld[c] = vel;
  s.prev[c] = mem;
  return finite4(pos) && finite4(vel);
}

}  // namespace ngrid
