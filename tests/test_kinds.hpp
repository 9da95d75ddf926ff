// The kinds a state's codes carry (kernels/particle_code.hpp), for the tests that check that the kind
// travels with its particle: counted, and checked against the ids setup gave (fluid 0 .. nFluid - 1,
// boundary particles the ids after).
#pragma once
#include <cstdint>

#include "kernels/host_state.hpp"

namespace ngrid::test {

struct KindCensus {
  long long fluid = 0, boundary = 0, wrong = 0;  // wrong: a kind its id does not match, or none known
};

inline KindCensus kindCensus(const HostState& s, std::uint32_t nFluid) {
  KindCensus k;
  for (std::size_t c = 0; c < s.size(); ++c) {
    const std::uint32_t code = s.id[c];
    if (!holdsParticle(code, s.nReal)) continue;
    const ParticleKind kind = kindOf(code);
    const ParticleKind expected = idOf(code) < nFluid ? ParticleKind::Fluid : ParticleKind::Boundary;
    k.fluid += kind == ParticleKind::Fluid;
    k.boundary += kind == ParticleKind::Boundary;
    k.wrong += kind != expected;
  }
  return k;
}

}  // namespace ngrid::test
