// The sort order of the neighbourhood grid: lines ascend by (key, id), the id as sortRank gives it
// (kernels/particle_code.hpp: the kind takes no part). -0 equals +0 under float comparison; fillers
// carry +inf keys and ids above every real id, so the order is total.
#pragma once
#include <cstdint>

#include "hd.hpp"
#include "particle_code.hpp"
#include "particle_state.hpp"

namespace ngrid {

enum class Axis : int { X = 0, Y = 1, Z = 2 };

NGRID_HD float axisKey(const Vec4& p, int axis) { return axis == 0 ? p.x : (axis == 1 ? p.y : p.z); }

NGRID_HD bool keyLess(float ka, std::uint32_t codeA, float kb, std::uint32_t codeB) {
  return ka < kb || (!(kb < ka) && sortRank(codeA) < sortRank(codeB));
}

}  // namespace ngrid
