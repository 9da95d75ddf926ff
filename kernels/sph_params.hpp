// Plain parameters handed to every backend: no CUDA, no config library.
#pragma once
#include <cstdint>

namespace ngrid {

struct SphParams {
  float h = 0, h2 = 0;          // smoothing radius (m) and its square
  float mass = 0;               // particle mass (kg)
  float rho0 = 0;               // rest density (kg/m^3)
  float stiffness = 0;          // k in p = k (rho - rho0) (m^2/s^2)
  float viscosity = 0;          // dynamic viscosity mu (Pa s)
  float dt = 0;                 // time step (s)
  float damping = 0;            // wall restitution d in [0, 1]
  float gravity[3] = {0, 0, 0}; // m/s^2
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
  std::uint32_t nReal = 0;      // ids >= nReal are inactive filler cells
  int clampNegativePressure = 0;
};

// Fills the derived coefficients from h, mass and viscosity.
void finishSphParams(SphParams& p);

}  // namespace ngrid
