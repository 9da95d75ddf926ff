// Where a run stands beside its state: what a checkpoint keeps so that a restart continues bit for
// bit. The simulation (src/) keeps one and the checkpoint (io/checkpoint.hpp) carries it as it is.
#pragma once

namespace ngrid {

struct RunPoint {
  long step = 0;
  double time = 0;          // s: the simulated time, a sum of the steps taken (WCSPH's vary)
  int verletStep = 0;       // WCSPH, Verlet: steps since the last Euler step
  double symplecticDt = 0;  // s: WCSPH, symplectic: the step the next step takes, chosen by this one's
                            // two interactions (DualSPHysics' SymplecticDtPre); 0 before the first
  long nextRelayoutTry = 0; // the step before which no re-layout is tried
  long relayoutBackoff = 5; // the current back-off (checks to wait after a refused re-layout)
};

}  // namespace ngrid
