#pragma once
// The one description of the scene interface: every function of the `firn`
// table and of its objects, with each argument's type, unit, default, range and
// meaning. The bindings check arguments against it (lua_args.hpp) and the user
// documentation is generated from it, so it is data, not code.
#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace firn::scene {

enum class ValueType { number, integer, string, boolean, vec3, function, table, material, region, list, any };

/// "number", "vec3", ... as the documentation and the error messages write it.
std::string_view type_name(ValueType type);

struct Bound {
  double value;
  bool inclusive;
};

/// Allowed interval of a number; either end may be open-ended.
struct Range {
  std::optional<Bound> lower, upper;
  bool contains(double x) const;
  bool empty() const { return !lower && !upper; }
  /// "> 0", ">= 0", "<= 1", "in (-1, 0.5)", "in (0, 1]"; "" when unbounded.
  std::string text() const;
};

struct KeySpec {
  std::string name;
  ValueType type;
  std::string unit;      ///< SI unit, "-" when dimensionless, "" when not a quantity
  /// Default as text. Empty: the key is required. In parentheses, e.g.
  /// "(out/<scene file stem>)": the binding computes it. Otherwise a Lua literal
  /// of the key's type (1e-7, true, "text", {0, 0, 0}) that the getters parse.
  std::string fallback;
  Range range;           ///< numbers and integers only: what the value must be
  std::string meaning;   ///< one line
  ValueType element = ValueType::any;  ///< list entries' type
  std::vector<std::string> choices;    ///< allowed strings (of the key, or of a list's string entries)
  bool finite = true;                  ///< numbers: refuse inf and NaN
  /// Numbers: the physically sane part of `range` (a radius up to 10 m): beyond it a value is a
  /// likely unit mistake, refused unless the run is forced (`--force`). Empty: no such bound.
  Range physical;

  bool required() const { return fallback.empty(); }
  bool computed_default() const { return !fallback.empty() && fallback.front() == '('; }
};

struct FunctionSchema {
  std::string name;       ///< as a scene writes it: "firn.material", "sim:lattice"
  std::string summary;    ///< one line
  std::vector<KeySpec> keys;
  std::string returns;    ///< what the call returns, "" for nothing
  bool positional = false;  ///< keys are positional arguments in this order, not fields of one table
  bool open_keys = false;   ///< any key is accepted (firn.params); `keys` is then empty

  const KeySpec* find(std::string_view key) const;
};

/// Every function of the scene interface, in documentation order.
const std::vector<FunctionSchema>& scene_schema();
/// The schema of one function; throws std::logic_error for a name not in scene_schema().
const FunctionSchema& schema_of(std::string_view function);

/// The candidate closest to `word` when it is plausibly a typo of it, else "".
std::string closest_match(std::string_view word, const std::vector<std::string>& candidates);
/// " (did you mean 'x'?)" or " (known: a, b, c)": the tail of an unknown-name message.
std::string unknown_name_hint(std::string_view word, const std::vector<std::string>& candidates);

/// A key's literal default parsed as its type (see KeySpec::fallback); throw
/// std::logic_error when the default is missing, computed or does not parse.
double default_number(const KeySpec& key);
long long default_integer(const KeySpec& key);
bool default_boolean(const KeySpec& key);
std::string default_string(const KeySpec& key);
std::array<double, 3> default_vec3(const KeySpec& key);

/// Shortest text that reads back as the same double (0.3, 1e-07, -0.001).
std::string format_number(double x);

}  // namespace firn::scene
