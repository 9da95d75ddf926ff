// Plain parameters handed to every backend: no CUDA, no config library.
#pragma once
#include <cstdint>

namespace ngrid {

enum PhysicsModel : int { kModelMueller = 0, kModelWcsph = 1 };
enum KernelKind : int { kKernelWendland = 0, kKernelCubic = 1 };
enum ViscosityModel : int { kViscosityArtificial = 0, kViscosityLaminar = 1 };
// Density diffusion (Fourtakas et al. 2019): none; DualSPHysics' DensityDT=2 (a fluid particle with a
// boundary neighbour has none); DensityDT=3 (fluid-fluid pairs only, everywhere).
enum DiffusionTerm : int { kDiffusionNone = 0, kDiffusionFourtakas = 1, kDiffusionFourtakasFull = 2 };
// The walls' and solids' boundary particles (boundary.model): DBC, dynamic boundary particles whose
// density follows the continuity equation (Crespo et al. 2007); mDBC, their density extrapolated
// from the fluid at a ghost node mirrored into the fluid (English et al. 2022, kernels/mdbc_math.hpp).
enum BoundaryModel : int { kBoundaryDbc = 0, kBoundaryMdbc = 1 };
// How mDBC carries the fluid at the ghost node back to the particle (boundary.mdbc_extrapolation):
// DualSPHysics 5.4's pressure cloning (the node's corrected density, then the hydrostatic pressure
// difference along the normal); English et al. 2022's linear extrapolation along the interpolated
// density gradient (DualSPHysics 5.0's SLIP_Vel0); or the node's Shepard value as it is.
enum MdbcExtrapolation : int { kMdbcPressureClone = 0, kMdbcGradient = 1, kMdbcShepard = 2 };

struct SphParams {
  int model = kModelMueller;
  float h = 0, h2 = 0;          // the neighbour cutoff (m) and its square: Mueller's h, WCSPH's support 2h
  float mass = 0;               // particle mass (kg)
  float rho0 = 0;               // rest density (kg/m^3)
  float gravity[3] = {0, 0, 0}; // m/s^2
  std::uint32_t nReal = 0;      // ids >= nReal are inactive cells (fillers, voids): kernels/particle_code.hpp
  std::uint32_t nFluid = 0;     // how many are fluid (the kind is in each code); the boundary particles'
                                // ids follow theirs, so mDBC's ghosts are indexed by id - nFluid

  // ---- physics.model = "mueller" (kernels/sph_math.hpp) ----
  float stiffness = 0;          // k in p = k (rho - rho0) (m^2/s^2)
  float viscosity = 0;          // dynamic viscosity mu (Pa s)
  float dt = 0;                 // time step (s)
  float damping = 0;            // wall restitution d in [0, 1]
  float lo[3] = {0, 0, 0};      // box minimum corner (m)
  float hi[3] = {0, 0, 0};      // box maximum corner (m)
  float wallRange = 0;          // m: the width of the walls' repulsive layer
  float wallStiffness = 0;      // m/s^2: the wall's push on a particle at the wall itself
  float wallDamping = 0;        // 1/s: damping of the normal velocity inside the layer
  float poly6 = 0;              // mass * 315 / (64 pi h^9)
  float spiky = 0;              // 45 / (pi h^6), the magnitude of the spiky gradient coefficient
  float viscLap = 0;            // 45 / (pi h^6), the viscosity Laplacian coefficient
  float pressureCoef = 0;       // mass * spiky / 2, of the pressure pair term
  float viscosityCoef = 0;      // viscosity * mass * viscLap, of the viscous pair term
  int clampNegativePressure = 0;

  // ---- physics.model = "wcsph" (kernels/wcsph_math.hpp) ----
  int kernel = kKernelWendland;
  int viscosityModel = kViscosityArtificial;
  int diffusionTerm = kDiffusionFourtakas;
  int boundaryModel = kBoundaryDbc;
  int mdbcExtrapolation = kMdbcPressureClone;
  int mdbcNoPenetration = 0;  // mDBC: the penetration control (kernels/mdbc_math.hpp noPenetrationShift), 1 on
  float dp = 0;                 // the lattice spacing (m): mDBC's condition number is scaled by dp^2
  float kh = 0, invKh = 0;      // the smoothing length h (m; the support is 2h) and 1 / h
  float wendlandA = 0;          // 21 / (16 pi h^3): W = A (1 - q/2)^4 (2q + 1), q = r / h
  float wendlandB = 0;          // -5 A / h^2: grad W = B (1 - q/2)^3 r_ab
  float cubicA2 = 0, cubicA24 = 0, cubicC1 = 0, cubicD1 = 0, cubicC2 = 0;  // cubic spline: 1/(pi h^3), its
                                // quarter, -3/(pi h^4), 9/(4 pi h^4), -3/(4 pi h^4)
  float cubicInvWdp = 0;        // 1 / W(2h/3), of the tensile correction
  float wendland2dA = 0;        // 7 / (4 pi h^2): the Wendland kernel in two dimensions (height probes)
  float cubic2dA2 = 0, cubic2dA24 = 0;  // 10 / (7 pi h^2) and its quarter: the cubic spline in two dimensions
  float c0 = 0;                 // speed of sound (m/s)
  float taitB = 0;              // c0^2 rho0 / 7 (Pa)
  float invRho0 = 0;
  float eta2 = 0;               // 0.01 h^2 (m^2)
  float alphaC0 = 0;            // alpha c0, artificial viscosity (m/s)
  float laminar4Nu = 0;         // 4 nu, laminar viscosity (m^2/s)
  float diffusionKhC0 = 0;      // delta 2h c0, density diffusion (m^2/s)
  float diffusionGz = 0;        // rho0 |g| / B (1/m): the hydrostatic part of the diffusion
  float rhoOutMin = 0, rhoOutMax = 0;  // kg/m^3: a fluid particle whose density leaves [min, max] is
                                // excluded (kernels/excluded.hpp); both 0: none is
};

// Mueller: fills the derived coefficients from h, mass and viscosity.
void finishSphParams(SphParams& p);

// WCSPH: sets model, h (= 2 kh) and every derived coefficient from the smoothing length kh (m), the
// sound speed c0 (m/s), rho0, the kernel, the viscosity model and diffusion term already in `p`, and
// alpha (artificial viscosity), nu (m^2/s, laminar) and delta (density diffusion).
void finishWcsphParams(SphParams& p, double kh, double c0, double alpha, double nu, double delta);

}  // namespace ngrid
