// The real particles of one rank's state, packed per array for the snapshot writers (internal to io/).
#pragma once
#include <cstdint>
#include <vector>

#include "kernels/host_state.hpp"
#include "kernels/particle_fields.hpp"

namespace ngrid::io {

struct PackedParticles {
  std::vector<float> pos, vel, rho, pr;  // x y z per particle, vx vy vz, density, pressure
  std::vector<std::uint32_t> id;
  std::vector<std::uint8_t> type;        // the ParticleKind: 0 fluid, 1 fixed boundary particle

  // Keeps the particles in the run (fillers, void cells and excluded particles skipped), in the order
  // of `s`, with their plain ids (idOf) and kinds.
  explicit PackedParticles(const HostState& s) {
    std::size_t n = 0;
    for (std::size_t c = 0; c < s.size(); ++c) n += isActive(s.id[c], s.nReal);
    pos.reserve(3 * n);
    vel.reserve(3 * n);
    rho.reserve(n);
    pr.reserve(n);
    id.reserve(n);
    type.reserve(n);
    for (std::size_t c = 0; c < s.size(); ++c) {
      if (!isActive(s.id[c], s.nReal)) continue;
      pos.insert(pos.end(), {s.posp[c].x, s.posp[c].y, s.posp[c].z});
      vel.insert(vel.end(), {s.veld[c].x, s.veld[c].y, s.veld[c].z});
      rho.push_back(stateDensity(s.veld[c]));
      pr.push_back(statePressure(s.posp[c]));
      id.push_back(idOf(s.id[c]));
      type.push_back(std::uint8_t(kindOf(s.id[c])));
    }
  }
  std::size_t size() const { return id.size(); }
};

}  // namespace ngrid::io
