#include <firn/options.hpp>

#include <algorithm>

namespace firn {

namespace {
std::string type_of(const OptionValue& v) {
  if (std::holds_alternative<double>(v)) return "number";
  if (std::holds_alternative<bool>(v)) return "boolean";
  return "string";
}
}  // namespace

void check_options(const std::string& owner, const Options& options, const std::vector<OptionSpec>& specs) {
  for (const auto& [key, value] : options) {
    auto it = std::find_if(specs.begin(), specs.end(), [&](const OptionSpec& s) { return s.name == key; });
    if (it == specs.end()) {
      std::string known;
      for (const auto& s : specs) known += (known.empty() ? "" : ", ") + s.name;
      throw Error(owner + ": unknown option '" + key + "' (known: " + (known.empty() ? "none" : known) + ")");
    }
    if (type_of(value) != it->type)
      throw Error(owner + ": option '" + key + "' must be a " + it->type + ", got a " + type_of(value));
  }
}

double option_number(const Options& o, const std::string& key, double fallback) {
  auto it = o.find(key);
  return it == o.end() ? fallback : std::get<double>(it->second);
}
bool option_bool(const Options& o, const std::string& key, bool fallback) {
  auto it = o.find(key);
  return it == o.end() ? fallback : std::get<bool>(it->second);
}
std::string option_string(const Options& o, const std::string& key, const std::string& fallback) {
  auto it = o.find(key);
  return it == o.end() ? fallback : std::get<std::string>(it->second);
}

}  // namespace firn
