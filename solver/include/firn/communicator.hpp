#pragma once
// The ranks of a distributed run, as the solver sees them: collective sums, extremes and byte
// exchanges. The solver speaks only to this interface; an MPI build supplies the one that speaks
// MPI (mpi_world). A Simulation without a communicator runs as one process, as it always has.
#include <cstdint>
#include <memory>
#include <vector>

namespace firn {

class Communicator {
 public:
  virtual ~Communicator() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  /// In place, over every rank; every rank gets the same values.
  virtual void sum(double* values, int count) = 0;
  virtual void sum(std::uint64_t* values, int count) = 0;
  virtual void max(double* values, int count) = 0;
  virtual void min(double* values, int count) = 0;
  bool any(bool mine) {
    std::uint64_t v = mine ? 1 : 0;
    sum(&v, 1);
    return v != 0;
  }
  /// Every rank sends out[q] to rank q (out has size() buffers) and receives what each rank sent
  /// it, in rank order.
  virtual std::vector<std::vector<char>> exchange(const std::vector<std::vector<char>>& out) = 0;
  /// Point to point with a few peers: sends send[k] to send_to[k] and fills recv[k] (sized by the
  /// caller) from recv_from[k].
  virtual void exchange_with(const std::vector<int>& send_to, const std::vector<std::vector<double>>& send,
                             const std::vector<int>& recv_from, std::vector<std::vector<double>>& recv) = 0;
  /// Every rank gets rank 0's bytes.
  virtual void broadcast(std::vector<char>& bytes) = 0;
  /// Ends every rank of the job with this exit status (a failing rank must not leave the others
  /// waiting for it).
  [[noreturn]] virtual void abort(int status) = 0;
};

/// Whether this build of the solver has MPI.
bool built_with_mpi();
/// Starts MPI (funneled threads: only the thread that started it calls MPI) and returns the
/// world's communicator; later calls return the same one. Throws firn::Error in a build without
/// MPI. MPI is finalised at exit.
std::shared_ptr<Communicator> mpi_world(int* argc = nullptr, char*** argv = nullptr);
/// The job size the launcher (mpirun, srun) gives this process in its environment, 1 without one.
int launcher_job_size();
/// Whether a launcher started this process (its variables are in the environment, even for -np 1).
bool started_by_mpi_launcher();

}  // namespace firn
