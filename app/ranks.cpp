// `firn run` under mpirun: see ranks.hpp.
#include "ranks.hpp"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <ostream>
#include <streambuf>

namespace firn::app {

namespace {

/// An ostream that writes nowhere: a rank other than 0 prints nothing.
class NullBuffer : public std::streambuf {
 protected:
  int overflow(int c) override { return c; }
};

}  // namespace

std::shared_ptr<Communicator> start_ranks(int& argc, char**& argv) {
  if (!built_with_mpi() || !started_by_mpi_launcher()) return nullptr;
  return mpi_world(&argc, &argv);
}

int share_go_ahead(Communicator& ranks, int status) {
  std::vector<char> bytes(sizeof status);
  std::memcpy(bytes.data(), &status, sizeof status);
  ranks.broadcast(bytes);
  std::memcpy(&status, bytes.data(), sizeof status);
  return status;
}

int run_scene_on_other_rank(scene::SceneOptions options, PluginRegistry& plugins, int (*exit_status)(int signal)) {
  static NullBuffer nowhere;
  static std::ostream silent(&nowhere);
  // Lua's print and firn.result: rank 0's only.
  if (!std::freopen("/dev/null", "w", stdout)) std::cerr << "firn: rank " << options.communicator->rank() << ": cannot silence stdout\n";
  options.out = options.progress = options.info = options.warnings = &silent;
  Communicator& ranks = *options.communicator;
  const int go = share_go_ahead(ranks, 0);
  if (go != 0) return go;  // rank 0 said why
  try {
    scene::run_scene(options, plugins);
  } catch (const scene::BadUsage&) {
    return 2;  // the command line's fault: rank 0 says it, and ends the job with status 2
  } catch (const scene::Interrupted&) {
    return exit_status(options.interrupt_signal ? options.interrupt_signal->load() : 0);  // rank 0 says where
  } catch (const std::exception& e) {
    std::cerr << "firn: rank " << ranks.rank() << " of " << ranks.size() << ": " << e.what() << std::endl;
    ranks.abort(1);  // the other ranks may be waiting for this one
  }
  return 0;
}

}  // namespace firn::app
