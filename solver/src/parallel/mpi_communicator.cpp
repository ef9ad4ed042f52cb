// The Communicator over MPI (an MPI build), and the refusal in a build without it.
#include <firn/communicator.hpp>
#include <firn/types.hpp>

#include <cstdlib>
#include <string>

#ifdef FIRN_WITH_MPI
#include <mpi.h>
#endif

namespace firn {

namespace {
// Open MPI, MPICH, PMIx and MVAPICH name the job's size (not SLURM_NTASKS: a batch script that
// starts one process has it too).
constexpr const char* job_size_variables[] = {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE", "MV2_COMM_WORLD_SIZE"};
}  // namespace

int launcher_job_size() {
  for (const char* name : job_size_variables)
    if (const char* v = std::getenv(name)) {
      const int n = std::atoi(v);
      if (n > 0) return n;
    }
  return 1;
}

bool started_by_mpi_launcher() {
  for (const char* name : job_size_variables)
    if (std::getenv(name)) return true;
  return false;
}

#ifdef FIRN_WITH_MPI

namespace {

class MpiCommunicator final : public Communicator {
 public:
  MpiCommunicator() {
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
  }
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  void sum(double* v, int n) override { MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD); }
  void sum(std::uint64_t* v, int n) override {
    MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD);
  }
  void max(double* v, int n) override { MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD); }
  void min(double* v, int n) override { MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_DOUBLE, MPI_MIN, MPI_COMM_WORLD); }

  std::vector<std::vector<char>> exchange(const std::vector<std::vector<char>>& out) override {
    std::vector<long long> send_bytes(static_cast<std::size_t>(size_)), recv_bytes(static_cast<std::size_t>(size_));
    for (int q = 0; q < size_; ++q) send_bytes[static_cast<std::size_t>(q)] = static_cast<long long>(out[static_cast<std::size_t>(q)].size());
    MPI_Alltoall(send_bytes.data(), 1, MPI_LONG_LONG, recv_bytes.data(), 1, MPI_LONG_LONG, MPI_COMM_WORLD);
    std::vector<std::vector<char>> in(static_cast<std::size_t>(size_));
    std::vector<MPI_Request> requests;
    requests.reserve(2 * static_cast<std::size_t>(size_));
    for (int q = 0; q < size_; ++q) {
      auto& buffer = in[static_cast<std::size_t>(q)];
      buffer.resize(static_cast<std::size_t>(recv_bytes[static_cast<std::size_t>(q)]));
      if (!buffer.empty()) {
        requests.emplace_back();
        MPI_Irecv(buffer.data(), static_cast<int>(buffer.size()), MPI_BYTE, q, tag_bytes, MPI_COMM_WORLD, &requests.back());
      }
    }
    for (int q = 0; q < size_; ++q) {
      const auto& buffer = out[static_cast<std::size_t>(q)];
      if (!buffer.empty()) {
        requests.emplace_back();
        MPI_Isend(buffer.data(), static_cast<int>(buffer.size()), MPI_BYTE, q, tag_bytes, MPI_COMM_WORLD, &requests.back());
      }
    }
    MPI_Waitall(static_cast<int>(requests.size()), requests.data(), MPI_STATUSES_IGNORE);
    return in;
  }

  void exchange_with(const std::vector<int>& send_to, const std::vector<std::vector<double>>& send,
                     const std::vector<int>& recv_from, std::vector<std::vector<double>>& recv) override {
    requests_.clear();
    for (std::size_t k = 0; k < recv_from.size(); ++k) {
      requests_.emplace_back();
      MPI_Irecv(recv[k].data(), static_cast<int>(recv[k].size()), MPI_DOUBLE, recv_from[k], tag_halo, MPI_COMM_WORLD,
                &requests_.back());
    }
    for (std::size_t k = 0; k < send_to.size(); ++k) {
      requests_.emplace_back();
      MPI_Isend(send[k].data(), static_cast<int>(send[k].size()), MPI_DOUBLE, send_to[k], tag_halo, MPI_COMM_WORLD,
                &requests_.back());
    }
    MPI_Waitall(static_cast<int>(requests_.size()), requests_.data(), MPI_STATUSES_IGNORE);
  }

  void broadcast(std::vector<char>& bytes) override {
    long long n = static_cast<long long>(bytes.size());
    MPI_Bcast(&n, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
    bytes.resize(static_cast<std::size_t>(n));
    MPI_Bcast(bytes.data(), static_cast<int>(n), MPI_BYTE, 0, MPI_COMM_WORLD);
  }

  [[noreturn]] void abort(int status) override {
    MPI_Abort(MPI_COMM_WORLD, status);
    std::exit(status);
  }

 private:
  static constexpr int tag_bytes = 101, tag_halo = 102;
  int rank_ = 0, size_ = 1;
  std::vector<MPI_Request> requests_;
};

void finalize_at_exit() {
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (!finalized) MPI_Finalize();
}

}  // namespace

bool built_with_mpi() { return true; }

std::shared_ptr<Communicator> mpi_world(int* argc, char*** argv) {
  static std::shared_ptr<Communicator> world;
  if (world) return world;
  int started = 0;
  MPI_Initialized(&started);
  if (!started) {
    int provided = 0;
    MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
    if (provided < MPI_THREAD_FUNNELED)
      throw Error("MPI gives thread level " + std::to_string(provided) + ", below the funneled level Firn needs");
    std::atexit(finalize_at_exit);
  }
  world = std::make_shared<MpiCommunicator>();
  return world;
}

#else

bool built_with_mpi() { return false; }

std::shared_ptr<Communicator> mpi_world(int*, char***) {
  throw Error("this build of Firn has no MPI: install libopenmpi-dev and openmpi-bin and build again (scripts/setup.sh)");
}

#endif

}  // namespace firn
