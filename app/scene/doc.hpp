#pragma once
// The scene reference, generated from the schema (schema.hpp) that the
// bindings check scenes against, so that the documentation cannot drift from
// what the program accepts. `firn doc` prints it; docs/scenes.md is its output.
#include <string>

namespace firn::scene {

/// The scene reference as Markdown: every function of scene_schema(), in
/// schema order, with a table of its keys (type, unit, default, range,
/// meaning). Deterministic: the same schema gives the same text, byte for byte.
std::string scene_reference_markdown();

}  // namespace firn::scene
