#pragma once
// `firn run` under mpirun (an MPI build): the ranks, rank 0's go-ahead once the run's folder is
// prepared, and the other ranks' part of the run (docs/cluster.md).
#include "scene/scene.hpp"

#include <firn/communicator.hpp>

#include <memory>

namespace firn::app {

/// The ranks when a launcher started this process in a build with MPI (MPI is started here,
/// before the command line is parsed); nullptr otherwise.
std::shared_ptr<Communicator> start_ranks(int& argc, char**& argv);
/// Rank 0 tells the others whether the run goes ahead (0) or with which exit status it stopped
/// before anything ran; every rank calls it and gets that status.
int share_go_ahead(Communicator& ranks, int status);
/// A rank other than 0: no output of its own but its pieces of the particle frames; waits for
/// rank 0's go-ahead, runs the scene, and on failure ends the whole job with its message.
/// An interrupt (every rank stopped at the same step, their checkpoint written) returns
/// exit_status(the signal).
int run_scene_on_other_rank(scene::SceneOptions options, PluginRegistry& plugins, int (*exit_status)(int signal));

}  // namespace firn::app
