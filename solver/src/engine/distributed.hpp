#pragma once
// A distributed run's share of the engine (distributed.cpp, ranks.cpp): which rank owns each
// local particle, the order every rank keeps its particles in, and the halo's send and receive
// lists.
//
// Each rank holds the particles it owns and ghosts: copies of the particles other ranks own
// within reach (2 rmax or the longest bond, plus the skin) of its box. Ghosts are not integrated
// (flagged fixed and ghost); their positions and velocities come from their owners after every
// drift (the halo phase). At a list build the owners send their particles anew (migration and
// ghosts at once), with the contact history and the bonds anchored at them (at the pair's
// particle of lower id), and every rank orders what it holds by (key, id): the key is the
// particle's cell in one grid over all the particles at the last re-sort (its slab across the
// longest axis, then Morton order within the slab, as the locality re-sort). Every rank's order is
// then the order of one process restricted to what it holds, so a particle's pairs and bonds,
// and the sums of its forces, come in the same order at any rank count: the same bits.
#include "../parallel/partition.hpp"

#include <firn/communicator.hpp>

#include <memory>
#include <vector>

namespace firn::detail {

struct Distributed {
  std::shared_ptr<Communicator> comm;
  int rank = 0, ranks = 1;
  bool partitioned = false;  ///< false until the first list build: every rank holds every particle
  Partition partition;
  std::vector<std::uint64_t> key;  ///< per local particle: its cell at the last re-sort
  std::vector<int> owner;          ///< per local particle
  std::size_t owned = 0;           ///< local particles this rank owns
  double halo = 0.0;               ///< the ghosts' reach at the last build, m
  // The halo: the owned particles each peer holds as ghosts, and the ghosts from each peer, both
  // in local order (which is the same order on both sides).
  std::vector<int> send_to, recv_from;
  std::vector<std::vector<std::size_t>> send_list, recv_list;
  std::vector<std::vector<double>> send_buffer, recv_buffer;
};

}  // namespace firn::detail
