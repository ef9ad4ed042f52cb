#include <firn/plugin.hpp>

#include <dlfcn.h>

#include <algorithm>

namespace firn {

namespace fs = std::filesystem;

namespace {
std::string file_name_of(const std::string& name) { return "firn_" + name + ".so"; }

std::string list_dirs(const std::vector<fs::path>& dirs) {
  std::string s;
  for (const auto& d : dirs) s += "\n  " + d.string();
  return s.empty() ? "\n  (no directories)" : s;
}
}  // namespace

PluginRegistry::PluginRegistry(std::vector<fs::path> search_dirs) : dirs_(std::move(search_dirs)) {}

std::vector<PluginFile> PluginRegistry::discover() const {
  std::vector<PluginFile> found;
  for (const auto& dir : dirs_) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) continue;
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(dir, ec)) files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      const std::string stem = f.filename().string();
      if (stem.rfind("firn_", 0) != 0 || f.extension() != ".so") continue;
      std::string name = f.stem().string().substr(5);
      if (std::none_of(found.begin(), found.end(), [&](const PluginFile& p) { return p.name == name; }))
        found.push_back({name, f});
    }
  }
  return found;
}

void PluginRegistry::load_file(const fs::path& path) {
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) throw Error("plugin " + path.string() + " could not be loaded: " + dlerror());
  using Entry = const FirnPluginInfo* (*)();
  auto entry = reinterpret_cast<Entry>(dlsym(handle, "firn_plugin_entry"));
  if (!entry) throw Error("plugin " + path.string() + " has no firn_plugin_entry function (not a Firn plugin?)");
  const FirnPluginInfo* info = entry();
  if (!info || info->abi != FIRN_PLUGIN_ABI)
    throw Error("plugin " + path.string() + " was built for plugin ABI " + std::to_string(info ? info->abi : -1) +
                ", this firn uses ABI " + std::to_string(FIRN_PLUGIN_ABI) + ": rebuild it against these headers");
  if (!info->name || (!info->create && !info->create_bond))
    throw Error("plugin " + path.string() + " returned an incomplete FirnPluginInfo");
  handles_.push_back(handle);
  infos_[info->name] = info;
}

const FirnPluginInfo* PluginRegistry::ensure_loaded(const std::string& name, const std::string& kind) {
  if (auto it = infos_.find(name); it != infos_.end()) return it->second;
  for (const auto& dir : dirs_) {
    const fs::path candidate = dir / file_name_of(name);
    std::error_code ec;
    if (!fs::exists(candidate, ec)) continue;
    load_file(candidate);
    auto it = infos_.find(name);
    if (it == infos_.end())
      throw Error("plugin file " + candidate.string() + " registers a law with another name; expected '" + name + "'");
    return it->second;
  }
  throw Error(kind + " plugin '" + name + "' not found: looked for " + file_name_of(name) + " in" +
              list_dirs(dirs_) + "\n(set FIRN_PLUGIN_PATH to add a directory; `firn info` lists the plugins found)");
}

std::unique_ptr<ContactLaw> PluginRegistry::create(const std::string& name) {
  const FirnPluginInfo* info = ensure_loaded(name, "contact law");
  if (!info->create) throw Error("plugin '" + name + "' is a bond law, not a contact law");
  std::unique_ptr<ContactLaw> law(info->create());
  if (!law) throw Error("plugin '" + name + "': its create() returned no contact law (a null pointer)");
  return law;
}

std::unique_ptr<BondLaw> PluginRegistry::create_bond(const std::string& name) {
  const FirnPluginInfo* info = ensure_loaded(name, "bond law");
  if (!info->create_bond) throw Error("plugin '" + name + "' is a contact law, not a bond law");
  std::unique_ptr<BondLaw> law(info->create_bond());
  if (!law) throw Error("plugin '" + name + "': its create_bond() returned no bond law (a null pointer)");
  return law;
}

std::string PluginRegistry::summary(const std::string& name) {
  const char* summary = ensure_loaded(name, "law")->summary;
  return summary ? summary : "(the plugin gives no summary)";
}

std::vector<std::string> PluginRegistry::loaded() const {
  std::vector<std::string> names;
  for (const auto& [n, info] : infos_) names.push_back(n);
  return names;
}

}  // namespace firn
