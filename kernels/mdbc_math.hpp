// Modified dynamic boundary conditions, mDBC (English, Dominguez, Vacondio, Crespo, Stansby, Lind,
// Chiapponi and Gomez-Gesteira, "Modified dynamic boundary conditions (mDBC) for general-purpose
// smoothed particle hydrodynamics (SPH)", Computational Particle Mechanics 9, 2022, 1-15).
//
// A wall's boundary particle b takes the density of the fluid at its ghost node g, the point b
// mirrored across the wall into the fluid, interpolated there with first-order (linear) consistency
// over the fluid within the support of g. With dr_j = g - x_j, V_j = m_j / rho_j, W_j = W(dr_j) and
// grad W_j its gradient at g, the unknowns y = (rho_g, -grad rho_g) solve A y = c with
//   A = sum_j V_j [ W_j        dr_j^T W_j        ]     c = sum_j m_j [ W_j      ]
//                 [ grad W_j   grad W_j dr_j^T   ]                   [ grad W_j ]
// (a linear field rho_j = rho_g - grad rho_g . dr_j satisfies it exactly). Then, by
// boundary.mdbc_extrapolation (kernels/sph_params.hpp):
// - gradient (English et al. 2022, DualSPHysics 5.0's SLIP_Vel0, JSphCpu_mdbc.cpp): where
//   |det A| >= 1e-3, rho_b = rho_g + grad rho_g . (x_b - g) = y_0 + (y_1, y_2, y_3) . (g - x_b); else
//   the Shepard value c_0 / A_00 where any fluid is near, else rho0.
// - pressure_clone (the default; DualSPHysics 5.4's mDBC2, KerInteractionMdbc2Correction_Fast): the
//   node's density rho_g = y_0 where A is invertible and well conditioned (dp^2 |A|_inf |A^-1|_inf
//   <= 50), else its Shepard value (at least rho0 where the kernel sum A_00 is under 0.1); its
//   pressure c0^2 (rho_g - rho0) is carried to the particle hydrostatically, p_b = p_g + rho0 g . n
//   (x_b - g) . n with n the unit normal towards the node, and rho_b = rho0 + p_b / c0^2. A node with
//   no fluid near gives rho0. Measured on the still tank (tests/test_wcsph_flows.cpp): the gradient
//   extrapolation there grows unstable under ngrid's Verlet scheme within a second, this does not.
// - shepard: the node's Shepard value as it is (rho0 with no fluid near).
// The density is not clamped otherwise.
#pragma once
#include <cmath>

#include "hd.hpp"
#include "particle_fields.hpp"
#include "particle_state.hpp"
#include "sph_params.hpp"
#include "wcsph_math.hpp"

namespace ngrid {

constexpr double kMdbcDeterminantLimit = 1e-3;

struct MdbcSums {
  double a[4][4] = {};
  double c[4] = {};

  // A fluid particle at pj (its density rhoj) for the ghost node g.
  NGRID_HD void add(const Vec4& g, const Vec4& pj, float rhoj, const SphParams& p) {
    const float dx = g.x - pj.x, dy = g.y - pj.y, dz = g.z - pj.z;
    const float r2 = dx * dx + dy * dy + dz * dz;
    if (!(r2 < p.h2)) return;
    const float r = sqrtf(r2), q = r * p.invKh;
    const double w = kernelShape(q, p.wendlandA, p.cubicA2, p.cubicA24, p);
    // The gradient vanishes at r = 0 (a ghost node on a fluid particle); the cubic's factor divides by r.
    const double fac = r2 < kMinPairDistance2 ? 0.0 : kernelGradFactorAt(r, q, p);
    const double dr[3] = {dx, dy, dz};
    const double row[4] = {w, fac * dx, fac * dy, fac * dz};  // W and grad W
    const double m = p.mass, v = m / double(rhoj);
    for (int i = 0; i < 4; ++i) {
      a[i][0] += v * row[i];
      for (int k = 0; k < 3; ++k) a[i][k + 1] += v * row[i] * dr[k];
      c[i] += m * row[i];
    }
  }

  // The density of the boundary particle whose ghost node lies at offset (g - x_b) from it.
  NGRID_HD float boundaryDensity(const Vec4& offset, const SphParams& p) const {
    if (!(a[0][0] > 0)) return p.rho0;  // no fluid near the node
    const double shepard = c[0] / a[0][0];
    double y[4], inv[4][4];
    if (p.mdbcExtrapolation == kMdbcShepard) return float(shepard);
    if (p.mdbcExtrapolation == kMdbcGradient) {
      if (solve(y, nullptr)) return float(y[0] + y[1] * offset.x + y[2] * offset.y + y[3] * offset.z);
      return float(shepard);
    }
    double rhoG = shepard;
    if (a[0][0] < 0.1) {
      if (rhoG < p.rho0) rhoG = p.rho0;  // a nearly empty support: no suction
    } else if (solve(y, inv) && conditionNumber(inv, p.dp) <= 50.0) {
      rhoG = y[0];
    }
    const double c2 = double(p.c0) * double(p.c0);
    const double len = sqrt(double(offset.x) * offset.x + double(offset.y) * offset.y + double(offset.z) * offset.z);
    double pb = c2 * (rhoG - double(p.rho0));
    if (len > 0) {
      // (x_b - g) . n = -len, n = offset / len: p_b = p_g - rho0 (g . offset).
      const double gn = (double(p.gravity[0]) * offset.x + double(p.gravity[1]) * offset.y +
                         double(p.gravity[2]) * offset.z) / len;
      pb -= double(p.rho0) * gn * len;
    }
    return float(double(p.rho0) + pb / c2);
  }

  // dp^2 |A|_inf |A^-1|_inf, the infinity-norm condition number scaled as DualSPHysics scales it.
  NGRID_HD double conditionNumber(const double inv[4][4], float dp) const {
    double na = 0, ni = 0;
    for (int i = 0; i < 4; ++i) {
      double ra = 0, ri = 0;
      for (int k = 0; k < 4; ++k) {
        ra += fabs(a[i][k]);
        ri += fabs(inv[i][k]);
      }
      na = ra > na ? ra : na;
      ni = ri > ni ? ri : ni;
    }
    return double(dp) * double(dp) * na * ni;
  }

  // y = A^-1 c (and A^-1 itself into inv, when given) by Gauss-Jordan elimination with partial
  // pivoting; false when |det A| is under the limit.
  NGRID_HD bool solve(double y[4], double inv[4][4]) const {
    double m[4][9];
    for (int i = 0; i < 4; ++i) {
      for (int k = 0; k < 4; ++k) {
        m[i][k] = a[i][k];
        m[i][5 + k] = i == k ? 1.0 : 0.0;
      }
      m[i][4] = c[i];
    }
    double det = 1.0;
    for (int col = 0; col < 4; ++col) {
      int pivot = col;
      for (int i = col + 1; i < 4; ++i)
        if (fabs(m[i][col]) > fabs(m[pivot][col])) pivot = i;
      if (pivot != col) {
        for (int k = 0; k < 9; ++k) {
          const double t = m[col][k];
          m[col][k] = m[pivot][k];
          m[pivot][k] = t;
        }
        det = -det;
      }
      det *= m[col][col];
      if (m[col][col] == 0.0) return false;
      const double d = 1.0 / m[col][col];
      for (int k = 0; k < 9; ++k) m[col][k] *= d;
      for (int i = 0; i < 4; ++i) {
        if (i == col) continue;
        const double f = m[i][col];
        for (int k = 0; k < 9; ++k) m[i][k] -= f * m[col][k];
      }
    }
    if (!(fabs(det) >= kMdbcDeterminantLimit)) return false;
    for (int i = 0; i < 4; ++i) {
      y[i] = m[i][4];
      if (inv)
        for (int k = 0; k < 4; ++k) inv[i][k] = m[i][5 + k];
    }
    return true;
  }
};

// The mDBC density (and Tait pressure) of the boundary particle in cell c of s, its ghost node at
// ghost[idOf(code) - nFluid] from it (boundary ids follow the fluid's, src/setup.hpp), over the fluid candidates neighbours(g, visit) lists around the node.
// It reads fluid particles only and writes boundary particles only: every cell may run at once.
template <class Neighbours>
NGRID_HD void mdbcCell(StateView s, std::size_t c, const Vec4* ghost, const SphParams& p, Neighbours&& neighbours) {
  const std::uint32_t id = s.id[c];
  if (!isBoundary(id, p)) return;
  const Vec4 pb = s.posp[c], off = ghost[idOf(id) - p.nFluid];
  const Vec4 g{pb.x + off.x, pb.y + off.y, pb.z + off.z, 0.0f};
  MdbcSums sums;
  neighbours(g, [&](std::size_t n) {
    if (isFluid(s.id[n], p)) sums.add(g, s.posp[n], stateDensity(s.veld[n]), p);
  });
  const float rho = sums.boundaryDensity(off, p);
  stateDensity(s.veld[c]) = rho;
  statePressure(s.posp[c]) = taitPressure(rho, p);
}

// mDBC's penetration control (boundary.mdbc_no_penetration), as DualSPHysics 5.4 has it for its mDBC
// (MDBC2_NoPen: JSphCpu::InteractionForcesFluid gathers it with ComputeNoPenVel, ComputeVerletVarsFluid
// and ComputeSymplecticCorr apply it). For the fluid particle at pa moving with va, over its boundary
// neighbours b closer than 1.25 dp that belong to a wall's first layer (the ghost offset |off| under
// 1.75 dp) and whose normal n = off / |off| puts the particle within 0.75 |off| of b along it
// (n . (pa - pb) < 0.75 |off|): on each axis a with |n_a| > 0.001 dp (and dr_a n_a < 0.75, in metres
// as DualSPHysics tests it) where the particle moves towards the wall (va_a n_a < 0), b is counted and
// adds -f va_a n_a^2, f = 3 - 4 max(|dr_a / n_a|, 0.25) (again in metres: at spacings under a metre
// the ratio stays at 0.25 and f = 2, a reflection of the velocity towards the wall). The result's
// axis a is the mean over the counted particles, w = 1 where any axis was counted (else all 0). Walls
// are fixed (DualSPHysics subtracts a moving wall's velocity; ngrid's do not move).
struct NoPenetrationSums {
  float count[3] = {0, 0, 0}, shift[3] = {0, 0, 0};

  NGRID_HD void add(const Vec4& pa, const Vec4& va, const Vec4& pb, const Vec4& off, const SphParams& p) {
    const float drx = pa.x - pb.x, dry = pa.y - pb.y, drz = pa.z - pb.z;
    const float rr2 = drx * drx + dry * dry + drz * drz, lim = 1.25f * p.dp;
    if (!(rr2 < lim * lim)) return;
    const float norm = sqrtf(off.x * off.x + off.y * off.y + off.z * off.z);
    if (!(norm > 0.0f) || !(norm < 1.75f * p.dp)) return;
    const float n[3] = {off.x / norm, off.y / norm, off.z / norm}, dr[3] = {drx, dry, drz}, v[3] = {va.x, va.y, va.z};
    if (!(n[0] * drx + n[1] * dry + n[2] * drz < 0.75f * norm)) return;
    for (int a = 0; a < 3; ++a) {
      if (!(dr[a] * n[a] < 0.75f) || !(fabsf(n[a]) > 0.001f * p.dp)) continue;
      if (!(v[a] * n[a] < 0.0f)) continue;  // not moving towards the wall
      const float ratio = fmaxf(fabsf(dr[a] / n[a]), 0.25f), factor = -4.0f * ratio + 3.0f;
      count[a] += 1.0f;
      shift[a] -= factor * v[a] * n[a] * n[a];
    }
  }
  NGRID_HD Vec4 result() const {
    Vec4 r{0, 0, 0, 0};
    float* out[3] = {&r.x, &r.y, &r.z};
    for (int a = 0; a < 3; ++a)
      if (count[a] > 0.0f) *out[a] = shift[a] / count[a], r.w = 1.0f;
    return r;
  }
};

// The penetration control's velocity shift of the particle in cell c of s (zero unless it is fluid),
// over the candidates neighbours(pa, visit) lists, the ghost offsets by boundary id.
template <class Neighbours>
NGRID_HD Vec4 noPenetrationShift(ConstStateView s, std::size_t c, const Vec4* ghost, const SphParams& p,
                                 Neighbours&& neighbours) {
  const std::uint32_t id = s.id[c];
  if (!isFluid(id, p)) return Vec4{0, 0, 0, 0};
  const Vec4 pa = s.posp[c], va = s.veld[c];
  NoPenetrationSums sums;
  neighbours(pa, [&](std::size_t n) {
    const std::uint32_t idn = s.id[n];
    if (isBoundary(idn, p)) sums.add(pa, va, s.posp[n], ghost[idOf(idn) - p.nFluid], p);
  });
  return sums.result();
}

// Applied to a fluid particle's new velocity (and so its displacement) on each axis the shift names
// (the density and pressure, w, untouched):
// v_a = v^n_a + shift_a and the step's displacement v_a dt from the position at n, posN (DualSPHysics'
// ComputeVerletVarsFluid and ComputeSymplecticCorr).
NGRID_HD void applyNoPenetration(Vec4& pos, Vec4& vel, const Vec4& posN, const Vec4& velN, const Vec4& shift, float dt) {
  if (!(shift.w > 0.0f)) return;
  if (shift.x != 0.0f) vel.x = velN.x + shift.x, pos.x = posN.x + vel.x * dt;
  if (shift.y != 0.0f) vel.y = velN.y + shift.y, pos.y = posN.y + vel.y * dt;
  if (shift.z != 0.0f) vel.z = velN.z + shift.z, pos.z = posN.z + vel.z * dt;
}

}  // namespace ngrid
