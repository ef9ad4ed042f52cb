// The lock and the check of a run's output folder (run_folder.hpp).
#include "run_folder.hpp"

#include "run_record.hpp"
#include "scene/checkpoint_ranks.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>

namespace fs = std::filesystem;

namespace firn::app {

namespace {

constexpr const char* checkpoint_name = "checkpoint.firn";

bool is_run_file(const fs::directory_entry& entry) {
  const std::string name = entry.path().filename().string();
  std::error_code error;
  if (entry.is_directory(error))
    return name == scene::rank_files_folder ||  // a checkpoint over MPI ranks
           name == "report" ||                   // firn report's pictures
           (name.rfind("simulation_", 0) == 0 && name.size() > 11 &&
            name.find_first_not_of("0123456789", 11) == std::string::npos);
  if (name == run_record_name || name == run_log_name || name == checkpoint_name || name == "report.html") return true;
  const std::string ext = entry.path().extension().string();
  return ext == ".pvd" || ext == ".vtp" || ext == ".vtu" || ext == ".csv";
}

std::string other_pid(int fd) {
  char text[32] = {};
  const ssize_t n = ::pread(fd, text, sizeof text - 1, 0);
  std::string pid = n > 0 ? std::string(text, static_cast<std::size_t>(n)) : std::string();
  while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
  return pid.empty() ? "unknown" : pid;
}

}  // namespace

FolderLock::FolderLock(const fs::path& dir) : file_(dir / folder_lock_name) {
  // Locked, the file must still be the one at the path: a run ending at that moment removes
  // it, and a lock on a removed file would lock nothing.
  for (int attempt = 0; attempt < 100; ++attempt) {
    fd_ = ::open(file_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) throw Error("cannot make the lock file " + file_.string() + ": " + std::strerror(errno));
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      const int why = errno;
      const std::string pid = other_pid(fd_);
      ::close(fd_);
      fd_ = -1;
      if (why == EWOULDBLOCK)
        throw FolderRefused(dir.string() + " is being written by another firn run (process " + pid +
                            "): wait for it to end, or give this run another folder with --out");
      throw Error("cannot lock " + file_.string() + ": " + std::strerror(why));
    }
    struct stat held {}, at_path {};
    if (::fstat(fd_, &held) == 0 && ::stat(file_.c_str(), &at_path) == 0 && held.st_ino == at_path.st_ino &&
        held.st_dev == at_path.st_dev)
      break;
    ::close(fd_);
    fd_ = -1;
  }
  if (fd_ < 0) throw Error("cannot lock " + file_.string() + ": it keeps being removed");
  const std::string pid = std::to_string(::getpid()) + "\n";
  // Without the id the lock still holds; only a refused run's message lacks it.
  [[maybe_unused]] const bool written =
      ::ftruncate(fd_, 0) == 0 && ::pwrite(fd_, pid.data(), pid.size(), 0) == static_cast<ssize_t>(pid.size());
}

FolderLock::~FolderLock() {
  if (fd_ < 0) return;
  ::unlink(file_.c_str());  // while still locked: a run waiting on it retries on the new file
  ::close(fd_);
}

std::vector<fs::path> run_files_in(const fs::path& dir) {
  std::vector<fs::path> files;
  std::error_code error;
  for (fs::directory_iterator it(dir, error), end; !error && it != end; it.increment(error))
    if (is_run_file(*it)) files.push_back(it->path());
  std::sort(files.begin(), files.end());
  return files;
}

namespace {

/// Only the record and log of a run that failed before it wrote anything else (a misspelt
/// --set, a Lua error in the set-up): replacing them loses nothing but that error's record.
bool only_a_failed_start(const fs::path& dir, const std::vector<fs::path>& files) {
  for (const auto& file : files) {
    const std::string name = file.filename().string();
    if (name != run_record_name && name != run_log_name) return false;
  }
  try {
    const std::string status = read_run_results(dir).status;
    return status == "failed" || status == "bad_usage";
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace

void prepare_run_folder(const fs::path& dir, bool overwrite) {
  const std::vector<fs::path> files = run_files_in(dir);
  if (files.empty()) return;
  if (overwrite || only_a_failed_start(dir, files)) {
    for (const auto& file : files) {
      std::error_code error;
      fs::remove_all(file, error);
      if (error)
        throw Error("--overwrite: cannot remove " + file.string() + " of the earlier run: " + error.message());
    }
    return;
  }
  std::error_code error;
  const bool checkpoint = fs::exists(dir / checkpoint_name, error);
  std::vector<std::string> others;
  for (const auto& file : files)
    if (!checkpoint || file.filename() != checkpoint_name) others.push_back(file.filename().string());
  std::string names;
  const std::size_t shown = std::min<std::size_t>(others.size(), 4);
  for (std::size_t k = 0; k < shown; ++k) names += (k ? ", " : "") + others[k];
  if (others.size() > shown) names += " and " + std::to_string(others.size() - shown) + " more";
  if (checkpoint)
    throw FolderRefused(dir.string() + " holds the checkpoint of an unfinished run (" +
                        (dir / checkpoint_name).string() + ")" + (names.empty() ? "" : " and its files (" + names + ")") +
                        ": continue that run with --resume " + dir.string() +
                        ", replace it with --overwrite (the checkpoint is lost), or give this run another folder "
                        "with --out");
  throw FolderRefused(dir.string() + " holds another run's files (" + names +
                      "): give --overwrite to replace them, or another folder with --out");
}

}  // namespace firn::app
