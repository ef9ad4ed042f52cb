// run.json and log.txt of a run (run_record.hpp, docs/output.md).
#include "run_record.hpp"

#include "firn_commit.hpp"  // generated at build time: FIRN_COMMIT
#include "scene/schema.hpp"  // format_number: the shortest text that reads back the same

#include <firn/build_info.hpp>
#include <firn/io.hpp>
#include <firn/types.hpp>

#include <nlohmann/json.hpp>

#include <sys/resource.h>
#include <sys/utsname.h>
#include <unistd.h>

#include <fcntl.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iostream>
#include <mutex>

namespace fs = std::filesystem;
using nlohmann::json;

namespace firn::app {

// ------------------------------------------------------------ log.txt

/// The log file both streams write into, through one lock: what reaches it keeps the order
/// in which the program wrote it. Text is held until a newline or a flush.
class OutputLog::Sink {
 public:
  Sink(const fs::path& file, bool append) : file_(file) {
    fd_ = ::open(file.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC | (append ? O_APPEND : O_TRUNC), 0644);
    if (fd_ < 0) throw Error("cannot write " + file.string() + ": " + std::strerror(errno));
  }
  ~Sink() {
    flush();
    ::close(fd_);
  }
  void write(const char* s, std::size_t n) {
    const std::lock_guard<std::mutex> lock(mutex_);
    pending_.append(s, n);
    if (std::memchr(s, '\n', n) || pending_.size() > 4096) flush_locked();
  }
  void flush() {
    const std::lock_guard<std::mutex> lock(mutex_);
    flush_locked();
  }

 private:
  void flush_locked() {
    std::size_t done = 0;
    while (done < pending_.size() && !failed_) {
      const ssize_t n = ::write(fd_, pending_.data() + done, pending_.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) failed_ = true;  // a full disk: the terminal still shows it all
      else done += static_cast<std::size_t>(n);
    }
    pending_.clear();
  }
  fs::path file_;
  int fd_ = -1;
  bool failed_ = false;
  std::string pending_;
  std::mutex mutex_;
};

/// A stream buffer that passes everything to the terminal's buffer (when there is one) and to the sink.
class OutputLog::Tee : public std::streambuf {
 public:
  Tee(std::streambuf* terminal, Sink& sink) : terminal_(terminal), sink_(sink) {}

 protected:
  int overflow(int c) override {
    if (c == traits_type::eof()) return traits_type::not_eof(c);
    const char ch = traits_type::to_char_type(c);
    sink_.write(&ch, 1);
    return terminal_ ? terminal_->sputc(ch) : c;
  }
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    sink_.write(s, static_cast<std::size_t>(n));
    return terminal_ ? terminal_->sputn(s, n) : n;
  }
  int sync() override {
    sink_.flush();
    return terminal_ ? terminal_->pubsync() : 0;
  }

 private:
  std::streambuf* terminal_;
  Sink& sink_;
};

OutputLog::OutputLog(const fs::path& file, bool append)
    : sink_(std::make_unique<Sink>(file, append)),
      out_(std::make_unique<Tee>(std::cout.rdbuf(), *sink_)),
      err_(std::make_unique<Tee>(std::cerr.rdbuf(), *sink_)),
      log_only_buf_(std::make_unique<Tee>(nullptr, *sink_)),
      log_only_(std::make_unique<std::ostream>(log_only_buf_.get())),
      old_out_(std::cout.rdbuf()),
      old_err_(std::cerr.rdbuf()) {
  std::cout.flush();
  std::cout.rdbuf(out_.get());
  std::cerr.rdbuf(err_.get());
}

OutputLog::~OutputLog() {
  log_only_->flush();
  std::cout.flush();
  std::cerr.flush();
  std::cout.rdbuf(old_out_);
  std::cerr.rdbuf(old_err_);
}

// ------------------------------------------------------------ run.json

namespace {

constexpr int record_format = 1;

double wall_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double cpu_now() {
  rusage usage{};
  if (::getrusage(RUSAGE_SELF, &usage) != 0) return 0.0;
  const auto seconds = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
  return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

std::string utc_now() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  ::gmtime_r(&t, &tm);
  char text[40];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%S", &tm);
  char with_ms[48];
  std::snprintf(with_ms, sizeof with_ms, "%s.%03dZ", text, static_cast<int>(ms));
  return with_ms;
}

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) return line.substr(line.find_first_not_of(" \t", colon + 1));
    }
  return "";
}

json host() {
  json h;
  char name[256] = {};
  h["name"] = ::gethostname(name, sizeof name - 1) == 0 ? std::string(name) : std::string();
  utsname u{};
  if (::uname(&u) == 0) {
    h["os"] = std::string(u.sysname) + " " + u.release;
    h["machine"] = u.machine;
  }
  h["cpus"] = static_cast<long>(::sysconf(_SC_NPROCESSORS_ONLN));
  h["cpu_model"] = cpu_model();
  return h;
}

/// A number for JSON, which has no NaN or infinity: those become null (their text goes beside).
json number(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }

json typed_value(const std::string& type, const std::string& text) {
  if (type == "boolean") return text == "true";
  if (type == "integer") return std::stoll(text);
  if (type == "number") return number(std::stod(text));
  return text;
}

std::string shell_quoted(const std::vector<std::string>& argv) {
  std::string line;
  for (std::size_t k = 0; k < argv.size(); ++k) {
    const std::string& arg = argv[k];
    const bool plain = !arg.empty() && arg.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                                             "0123456789_./=,:+-@%") == std::string::npos;
    if (k) line += ' ';
    if (plain) {
      line += arg;
      continue;
    }
    line += '\'';
    for (const char c : arg) line += c == '\'' ? std::string("'\\''") : std::string(1, c);
    line += '\'';
  }
  return line;
}

}  // namespace

RunRecord::RunRecord(RunStart start)
    : start_(std::move(start)), start_time_(utc_now()), start_wall_(wall_now()), start_cpu_(cpu_now()) {
  write("running", std::nullopt, "", scene::SceneOutcome{}, false);
}

void RunRecord::finish(int exit_status, const std::string& status, const std::string& reason,
                       const scene::SceneOutcome& outcome) {
  write(status, exit_status, reason, outcome, true);
}

void RunRecord::write(const std::string& status, std::optional<int> exit_status, const std::string& reason,
                      const scene::SceneOutcome& outcome, bool ended) {
  const BuildInfo b = build_info();
  json r;
  r["record_format"] = record_format;
  r["status"] = status;
  r["exit_status"] = exit_status ? json(*exit_status) : json(nullptr);
  r["reason"] = reason;
  r["version"] = b.version;
  r["commit"] = FIRN_COMMIT;
  r["build"] = {{"type", FIRN_BUILD_TYPE},
                {"options", FIRN_BUILD_OPTIONS},
                {"openmp", b.openmp},
                {"compiler", b.compiler},
                {"lane_loops", b.lane_loops}};
  r["command_line"] = shell_quoted(start_.argv);
  r["argv"] = start_.argv;
  std::error_code error;
  r["working_dir"] = fs::current_path(error).string();
  r["scene"] = start_.scene.string();
  r["out"] = start_.dir.string();
  r["resumed_from"] = start_.resumed_from.empty() ? json(nullptr) : json(start_.resumed_from.string());
  r["set"] = start_.sets;
  json params = json::object();
  for (const auto& p : outcome.params)
    params[p.name] = {{"value", typed_value(p.type, p.value)},
                      {"default", typed_value(p.type, p.default_value)},
                      {"set", p.from_set}};
  r["parameters"] = params;
  r["threads"] = start_.threads;
  r["ranks"] = start_.ranks;
  r["host"] = host();
  r["pid"] = static_cast<long>(::getpid());
  r["start_time"] = start_time_;
  r["end_time"] = ended ? json(utc_now()) : json(nullptr);
  r["wall_s"] = ended ? json(wall_now() - start_wall_) : json(nullptr);
  r["cpu_s"] = ended ? json(cpu_now() - start_cpu_) : json(nullptr);
  r["steps"] = outcome.steps;
  r["particle_steps"] = outcome.particle_steps;
  r["stepping_s"] = outcome.stepping_seconds;
  r["particle_steps_per_s"] =
      outcome.stepping_seconds > 0 ? json(outcome.particle_steps / outcome.stepping_seconds) : json(nullptr);
  r["timestep_fraction"] = outcome.timestep_fraction > 0 ? json(outcome.timestep_fraction) : json(nullptr);
  json results = json::array();
  for (const auto& result : outcome.results) {
    json one{{"name", result.name}, {"value", number(result.value)}, {"unit", result.unit}};
    if (!std::isfinite(result.value)) one["value_text"] = scene::format_number(result.value);
    one["paper"] = result.paper.empty() ? json(nullptr) : json(result.paper);
    results.push_back(std::move(one));
  }
  r["results"] = results;
  json dirs = json::array();
  for (const auto& dir : outcome.output_dirs) dirs.push_back(dir.string());
  r["output_dirs"] = dirs;
  // Text that is not UTF-8 (a path, an argument) is written with U+FFFD, not refused.
  io::write_file_atomically(start_.dir / run_record_name,
                            r.dump(2, ' ', false, json::error_handler_t::replace) + "\n");
}

// ------------------------------------------------------------ reading it back

RunResults read_run_results(const fs::path& run_dir) {
  const fs::path file = run_dir / run_record_name;
  std::ifstream in(file);
  if (!in) throw Error(file.string() + ": no run record (the run did not start, or is not a firn run)");
  json r;
  try {
    r = json::parse(in);
  } catch (const json::exception& e) {
    throw Error(file.string() + ": not a run record: " + e.what());
  }
  RunResults out;
  try {
    if (!r.is_object() || !r.contains("record_format") || !r.contains("status"))
      throw Error(file.string() + ": not a run record (no record_format or status)");
    const auto optional_number = [&](const char* key) -> std::optional<double> {
      if (!r.contains(key) || r[key].is_null()) return std::nullopt;
      return r[key].get<double>();
    };
    out.status = r["status"].get<std::string>();
    if (r.contains("exit_status") && !r["exit_status"].is_null()) out.exit_status = r["exit_status"].get<int>();
    out.reason = r.value("reason", "");
    out.steps = r.value("steps", std::int64_t{0});
    out.particle_steps_per_s = optional_number("particle_steps_per_s");
    out.timestep_fraction = optional_number("timestep_fraction");
    out.wall_s = optional_number("wall_s");
    out.cpu_s = optional_number("cpu_s");
    out.pid = r.value("pid", -1L);
    for (const auto& one : r.value("results", json::array())) {
      RunResultValue v;
      v.name = one.at("name").get<std::string>();
      v.unit = one.value("unit", "");
      if (one.contains("paper") && one["paper"].is_string()) v.paper = one["paper"].get<std::string>();
      const json& value = one.at("value");
      if (value.is_number()) v.value = value.get<double>();
      else v.value = std::strtod(one.value("value_text", "nan").c_str(), nullptr);
      out.results.push_back(std::move(v));
    }
  } catch (const json::exception& e) {
    throw Error(file.string() + ": not a run record: " + e.what());
  }
  return out;
}

}  // namespace firn::app
