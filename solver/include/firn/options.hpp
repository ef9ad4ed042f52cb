#pragma once
// Named options passed from a scene to a plugin (a contact law's `rolling = "epsd"`, ...).
#include <firn/types.hpp>

#include <map>
#include <string>
#include <variant>
#include <vector>

namespace firn {

using OptionValue = std::variant<double, bool, std::string>;
using Options = std::map<std::string, OptionValue>;

/// Documentation and validation of one option a plugin accepts.
struct OptionSpec {
  std::string name;
  std::string type;     ///< "number", "boolean" or "string"
  std::string unit;     ///< SI unit or "-"
  std::string fallback; ///< default, as text
  std::string meaning;
};

/// Throws firn::Error naming `owner` and the key when `options` holds a key
/// that `specs` does not list, or a value of the wrong type.
void check_options(const std::string& owner, const Options& options, const std::vector<OptionSpec>& specs);

double option_number(const Options& o, const std::string& key, double fallback);
bool option_bool(const Options& o, const std::string& key, bool fallback);
std::string option_string(const Options& o, const std::string& key, const std::string& fallback);

}  // namespace firn
