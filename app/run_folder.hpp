#pragma once
// Output folders do not mix runs (docs/output.md): one run writes a folder at a time (a lock
// file), and a fresh run into a folder holding another run's files refuses, unless told to
// replace them (--overwrite) or to continue that run (--resume).
#include <firn/types.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace firn::app {

/// The folder cannot be used as asked: bad usage (exit status 2). The message names the
/// folder and says what to do.
class FolderRefused : public Error {
 public:
  using Error::Error;
};

/// An exclusive lock on a run's folder: DIR/.firn.lock, holding the process id, locked with
/// flock (so the kernel releases it when the process dies, even by SIGKILL). Removed when
/// the lock ends.
class FolderLock {
 public:
  /// Throws FolderRefused naming the folder and the other run's process id when another
  /// process holds it, Error when the lock file cannot be made.
  explicit FolderLock(const std::filesystem::path& dir);
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  std::filesystem::path file_;
  int fd_ = -1;
};

inline constexpr const char* folder_lock_name = ".firn.lock";

/// The files and folders in `dir` that a firn run writes: run.json, log.txt, checkpoint.firn,
/// *.pvd, *.vtp, *.vtu, *.csv, and the simulation_N/ folders of a scene's further
/// simulations. Other files (a mesh the user keeps there, a plot) are not a run's. Sorted.
std::vector<std::filesystem::path> run_files_in(const std::filesystem::path& dir);

/// Before a fresh run writes `dir` (a folder that exists): when it holds another run's
/// files, removes them if `overwrite`, and otherwise throws FolderRefused naming the folder
/// and the files, and suggesting --overwrite, another --out, or --resume when a checkpoint
/// is there. The lock file is not a run's file. A folder holding only the run.json and log.txt
/// of a run that failed (before it wrote any output) is reused as if empty.
void prepare_run_folder(const std::filesystem::path& dir, bool overwrite);

}  // namespace firn::app
