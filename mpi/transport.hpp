// Halo transports behind one interface: a channel is a fixed set of sends and receives between
// neighbour ranks, registered once per grid layout (the plan) and started every step (the apply).
//
//   mpi:  host buffers, persistent MPI requests (MPI_Send_init / MPI_Recv_init, MPI_Startall).
//         Always built; with the GPU backend the halo layers are staged through the host.
//   nccl: device buffers, ncclSend / ncclRecv grouped on the transport's stream, communicator
//         bootstrapped over MPI. Built only with CUDA and NCCL (NGRID_HAVE_NCCL); tested on one GPU
//         as a rank exchanging with itself. A simulation cannot use it yet: NgridBackend does not
//         expose device views of its layers, so HaloExchange refuses it with a message that says so.
#pragma once
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "comm.hpp"

namespace ngrid {

struct HaloMessage {
  int peer;           // rank in the simulation's communicator
  int tag;
  void* data;         // host or device memory, as the transport says
  std::size_t bytes;
};

class HaloTransport {
 public:
  virtual ~HaloTransport() = default;
  virtual std::string name() const = 0;
  virtual bool deviceBuffers() const = 0;  // whether message data points to device memory
  // Registers a channel; the buffers must stay where they are until the transport is destroyed.
  virtual int addChannel(const std::vector<HaloMessage>& sends, const std::vector<HaloMessage>& recvs) = 0;
  virtual void start(int channel) = 0;  // posts every receive, then every send
  virtual bool test(int channel) = 0;   // drives progress; true once every message is complete
  virtual void wait(int channel) = 0;   // until every message is complete
  virtual void reset() = 0;             // drops every channel (a new plan follows)
};

// "mpi" or "nccl". gpusOnNode: CUDA devices visible to this rank (0 on the CPU backend).
std::unique_ptr<HaloTransport> makeHaloTransport(const std::string& name, const Comm& comm, int gpusOnNode);
std::unique_ptr<HaloTransport> makeMpiTransport(const Comm& comm);
#if NGRID_HAVE_NCCL
std::unique_ptr<HaloTransport> makeNcclTransport(const Comm& comm, int gpusOnNode);
#endif

}  // namespace ngrid
