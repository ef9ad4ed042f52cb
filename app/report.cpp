#include "report.hpp"

#include "scripts_dir.hpp"

#include <cerrno>
#include <cstdio>
#include <iostream>
#include <string>
#include <system_error>
#include <vector>

#include <spawn.h>
#include <sys/wait.h>

extern char** environ;

namespace fs = std::filesystem;

namespace firn::app {

namespace {

constexpr int not_found = 127;   ///< as a shell says of a program it cannot find
constexpr int no_matplotlib = 3;  ///< report.py's exit status when matplotlib is missing

/// Runs `argv` (argv[0] looked up on PATH) and waits for it: its exit status, 128 + N when a
/// signal N killed it, not_found when it could not be started.
int run_program(const std::vector<std::string>& argv) {
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  std::cout << std::flush;
  std::cerr << std::flush;
  std::fflush(stdout);
  std::fflush(stderr);
  pid_t pid = 0;
  if (::posix_spawnp(&pid, args[0], nullptr, nullptr, args.data(), environ) != 0) return not_found;
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return not_found;
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return 1;
}

}  // namespace

int write_report(const fs::path& dir, bool render, std::ostream& err) {
  const fs::path script = firn_script("report.py");
  std::error_code error;
  if (!fs::is_regular_file(script, error)) {
    err << "firn: report: the script " << script.string() << " is missing (FIRN_SCRIPT_DIR can name the folder "
        << "holding report.py); no report for " << dir.string() << std::endl;
    return 1;
  }
  int code = not_found;
  for (const char* python : {"/usr/bin/python3", "python3"}) {
    if (python[0] == '/' && !fs::exists(python, error)) continue;
    std::vector<std::string> argv{python, script.string(), dir.string()};
    if (!render) argv.push_back("--no-render");
    code = run_program(argv);
    if (code != no_matplotlib && code != not_found) break;  // else the next python3 may have it
  }
  if (code == not_found) {
    err << "firn: report: python3 was not found (Debian: python3 and python3-matplotlib); no report for "
        << dir.string() << std::endl;
    return 1;
  }
  if (code == no_matplotlib) {
    err << "firn: report: python3 has no matplotlib (Debian: python3-matplotlib); no report for " << dir.string()
        << std::endl;
    return 1;
  }
  return code;
}

void report_after_run(const fs::path& dir, std::ostream& err) {
  const int code = write_report(dir, true, err);
  if (code != 0)
    err << "firn: warning: the report of " << dir.string() << " was not written (exit status " << code
        << "); the run's exit status is its own. Try again with: firn report " << dir.string() << std::endl;
}

}  // namespace firn::app
