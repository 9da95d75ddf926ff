#include "halo_exchange.hpp"

#include <algorithm>
#include <stdexcept>

namespace ngrid {
namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0, Clock::time_point t1) {
  return std::chrono::duration<double, std::milli>(t1 - t0).count();
}

// Tags: fields * 16 + array * 4 + direction (0: travelling up, towards rank + 1; 1: down).
int tag(int fields, int array, int dir) { return 1000 + fields * 16 + array * 4 + dir; }

}  // namespace

HaloExchange::HaloExchange(const Comm& comm, const SlabDecomposition& d, HaloTransport& t) : comm_(comm), t_(t) {
  if (d.ranks() != comm.size) throw std::logic_error("halo exchange: the decomposition is for another rank count");
  if (t.deviceBuffers())
    throw std::runtime_error("halo exchange: the " + t.name() +
                             " transport works on device buffers, which NgridBackend does not expose; use --transport mpi");
  const int r = comm.rank;
  rz_ = d.halo();
  own0_ = d.haloBelow(r);
  own1_ = own0_ + d.owned(r);
  const bool lo = r > 0, hi = r + 1 < comm.size;
  in0_ = lo ? own0_ + rz_ : own0_;
  in1_ = hi ? own1_ - rz_ : own1_;
  if (in0_ >= in1_) in0_ = in1_ = own1_;
  cells_ = d.layerCells() * std::size_t(rz_);
  if (lo) {
    below_.present = true;
    below_.peer = r - 1;
    below_.sendLayer = own0_;
    below_.recvLayer = 0;
  }
  if (hi) {
    above_.present = true;
    above_.peer = r + 1;
    above_.sendLayer = own1_ - rz_;
    above_.recvLayer = own1_;
  }
  for (Side* s : {&below_, &above_})
    if (s->present) {
      s->send.resize(cells_);
      s->recv.resize(cells_);
      s->send.dims = s->recv.dims = {d.global().nx, d.global().ny, rz_};
    }
  addChannels();
}

void HaloExchange::addChannels() {
  for (int f = 0; f < 3; ++f) {
    std::vector<HaloMessage> sends, recvs;
    for (int side = 0; side < 2; ++side) {
      Side& s = side == 0 ? below_ : above_;
      if (!s.present || cells_ == 0) continue;
      const int sendDir = side == 0 ? 1 : 0, recvDir = side == 0 ? 0 : 1;
      auto add = [&](int array, void* out, void* in, std::size_t bytes) {
        sends.push_back({s.peer, tag(f, array, sendDir), out, bytes});
        recvs.push_back({s.peer, tag(f, array, recvDir), in, bytes});
      };
      add(0, s.send.posp.data(), s.recv.posp.data(), cells_ * sizeof(Vec4));
      if (f >= 1) add(1, s.send.veld.data(), s.recv.veld.data(), cells_ * sizeof(Vec4));
      if (f >= 2) add(2, s.send.id.data(), s.recv.id.data(), cells_ * sizeof(std::uint32_t));
    }
    channel_[f] = t_.addChannel(sends, recvs);
  }
}

std::size_t HaloExchange::bytesPerExchange(HaloFields f) const {
  const std::size_t per = f == HaloFields::Positions ? sizeof(Vec4)
                          : f == HaloFields::PositionsVelocities ? 2 * sizeof(Vec4)
                                                                 : kBytesPerParticleBuffer;
  return std::size_t(neighbours()) * cells_ * per;
}

void HaloExchange::begin(NgridBackend& b, Buffer buf, HaloFields f) {
  if (active_) throw std::logic_error("halo exchange: begin while an exchange is in progress");
  active_ = true;
  complete_ = neighbours() == 0;
  buf_ = buf;
  fields_ = f;
  if (complete_) return;
  const auto t0 = Clock::now();
  // getLayers resizes to the same size: the buffers, and the channels that point into them, stay put.
  for (Side* s : {&below_, &above_})
    if (s->present) b.getLayers(buf, s->sendLayer, rz_, s->send);
  t_.start(channel_[int(f)]);
  started_ = Clock::now();
  counters_.blockedMs += msSince(t0, started_);
}

bool HaloExchange::poll() {
  if (!active_) return true;
  if (!complete_ && t_.test(channel_[int(fields_)])) {
    complete_ = true;
    completed_ = Clock::now();
  }
  return complete_;
}

void HaloExchange::end(NgridBackend& b) {
  if (!active_) throw std::logic_error("halo exchange: end without begin");
  active_ = false;
  if (neighbours() == 0) return;
  const auto t0 = Clock::now();
  if (!complete_) {
    t_.wait(channel_[int(fields_)]);
    complete_ = true;
    completed_ = t0;  // still in flight when the interior work ended: hidden until now
  }
  for (Side* s : {&below_, &above_})
    if (s->present) b.setLayers(buf_, s->recvLayer, rz_, s->recv);
  const auto t1 = Clock::now();
  counters_.blockedMs += msSince(t0, t1);
  counters_.hiddenMs += std::max(0.0, msSince(started_, std::min(completed_, t0)));
  counters_.bytesSent += double(bytesPerExchange(fields_));
  ++counters_.exchanges;
}

HaloCounters HaloExchange::takeCounters() {
  HaloCounters c = counters_;
  counters_ = {};
  return c;
}

}  // namespace ngrid
