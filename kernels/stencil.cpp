#include "stencil.hpp"

#include <stdexcept>
#include <string>

namespace ngrid {

std::vector<CellOffset> buildStencil(const StencilSpec& s) {
  if (s.rx < 0 || s.ry < 0 || s.rz < 0)
    throw std::invalid_argument("stencil radii must be >= 0, got rx=" + std::to_string(s.rx) +
                                " ry=" + std::to_string(s.ry) + " rz=" + std::to_string(s.rz));
  std::vector<CellOffset> out;
  // Clipped to the ellipsoid of semi-axes r + 1/2, so that each axis keeps its full reach.
  auto term = [](int d, int r) { return double(d) * d / ((r + 0.5) * (r + 0.5)); };
  for (int dk = -s.rz; dk <= s.rz; ++dk)
    for (int dj = -s.ry; dj <= s.ry; ++dj)
      for (int di = -s.rx; di <= s.rx; ++di) {
        if (s.ellipsoid && term(di, s.rx) + term(dj, s.ry) + term(dk, s.rz) > 1.0 + 1e-9) continue;
        out.push_back({di, dj, dk});
      }
  return out;
}

}  // namespace ngrid
