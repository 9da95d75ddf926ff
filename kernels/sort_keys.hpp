// The sort order of the neighbourhood grid: lines ascend by (key, id). -0 equals +0 under float
// comparison; fillers carry +inf keys and ids above every real id, so the order is total.
#pragma once
#include <cstdint>

#include "hd.hpp"
#include "particle_state.hpp"

namespace ngrid {

enum class Axis : int { X = 0, Y = 1, Z = 2 };

NGRID_HD float axisKey(const Vec4& p, int axis) { return axis == 0 ? p.x : (axis == 1 ? p.y : p.z); }

NGRID_HD bool keyLess(float ka, std::uint32_t ia, float kb, std::uint32_t ib) {
  return ka < kb || (!(kb < ka) && ia < ib);
}

}  // namespace ngrid
