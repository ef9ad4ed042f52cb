#pragma once
// Plugin entry point and the registry of contact laws.
//
// A plugin is a shared module firn_NAME.so that exports one C function,
// firn_plugin_entry, returning a FirnPluginInfo. Write it with FIRN_PLUGIN(...).
#include <firn/bond_law.hpp>
#include <firn/contact_law.hpp>

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

/// Bumped whenever a public header changes a class layout or virtual table.
#define FIRN_PLUGIN_ABI 2

extern "C" {
struct FirnPluginInfo {
  int abi;                 ///< FIRN_PLUGIN_ABI the plugin was built against
  const char* name;        ///< law name a scene uses, equal to the file's NAME
  const char* summary;     ///< one line for `firn info`
  firn::ContactLaw* (*create)();     ///< a contact law, or null
  firn::BondLaw* (*create_bond)();   ///< a bond law, or null
};
}

/// Defines the exported entry point of a plugin whose contact law class is LawClass.
#define FIRN_PLUGIN(LawClass, law_name, law_summary)                                       \
  extern "C" __attribute__((visibility("default"))) const FirnPluginInfo*                   \
  firn_plugin_entry() {                                                                     \
    static const FirnPluginInfo info{FIRN_PLUGIN_ABI, law_name, law_summary,                \
                                     []() -> firn::ContactLaw* { return new LawClass; }, nullptr}; \
    return &info;                                                                           \
  }

/// The same for a bond law class.
#define FIRN_BOND_PLUGIN(LawClass, law_name, law_summary)                                  \
  extern "C" __attribute__((visibility("default"))) const FirnPluginInfo*                   \
  firn_plugin_entry() {                                                                     \
    static const FirnPluginInfo info{FIRN_PLUGIN_ABI, law_name, law_summary, nullptr,       \
                                     []() -> firn::BondLaw* { return new LawClass; }};      \
    return &info;                                                                           \
  }

namespace firn {

/// A plugin found on disk, not necessarily loaded.
struct PluginFile {
  std::string name;
  std::filesystem::path path;
};

/// Finds plugin modules in a list of directories and loads them on demand.
/// The registry keeps loaded modules open for the life of the process.
class PluginRegistry {
 public:
  explicit PluginRegistry(std::vector<std::filesystem::path> search_dirs);

  const std::vector<std::filesystem::path>& search_dirs() const { return dirs_; }
  /// Every firn_*.so in the search directories (first one wins per name).
  std::vector<PluginFile> discover() const;
  /// Loads (once) and instantiates the named law. Throws firn::Error naming the
  /// plugin and every directory searched when it is missing or broken.
  std::unique_ptr<ContactLaw> create(const std::string& name);
  /// The same for a bond law.
  std::unique_ptr<BondLaw> create_bond(const std::string& name);
  /// Summary line of a loaded plugin.
  std::string summary(const std::string& name);
  /// Loads a module from an explicit path (tests, out-of-tree development).
  void load_file(const std::filesystem::path& path);
  std::vector<std::string> loaded() const;

 private:
  const FirnPluginInfo* ensure_loaded(const std::string& name, const std::string& kind);
  std::vector<std::filesystem::path> dirs_;
  std::map<std::string, const FirnPluginInfo*> infos_;
  std::vector<void*> handles_;  // dlopen handles, never closed: laws live as long as the process
};

}  // namespace firn
