// The named slots of the state's float4s (kernels/particle_state.hpp), so that the math reads
// `stateDensity(va)`, never a bare `.w`; the layout stays the float4's, host and device alike:
//
//   posp       (x, y, z, pressure)             statePressure
//   veld       (vx, vy, vz, density)           stateDensity (also WCSPH's memory `prev`: v and rho
//                                              of the step before)
//   res        (ax, ay, az, density rate)      densityRate: an interaction's result, per cell
#pragma once
#include "hd.hpp"
#include "particle_state.hpp"

namespace ngrid {

NGRID_HD float statePressure(const Vec4& posp) { return posp.w; }
NGRID_HD float& statePressure(Vec4& posp) { return posp.w; }

NGRID_HD float stateDensity(const Vec4& veld) { return veld.w; }
NGRID_HD float& stateDensity(Vec4& veld) { return veld.w; }

NGRID_HD float densityRate(const Vec4& res) { return res.w; }

}  // namespace ngrid
