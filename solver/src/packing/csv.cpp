// The CSV packing reader (sim:read_packing): one sphere a line, x, y, z, radius.
#include <firn/packing.hpp>

#include "internal.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <numeric>
#include <random>
#include <sstream>
#include <stdexcept>

namespace firn {

using detail::density_text;
using detail::number_text;
using detail::vec_text;

namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> fields;
  for (;;) {
    const auto comma = line.find(',');
    fields.push_back(trim(line.substr(0, comma)));
    if (comma == std::string_view::npos) return fields;
    line.remove_prefix(comma + 1);
  }
}

}  // namespace

PackingFile read_packing_csv(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw Error("packing file '" + path.string() + "': cannot open it");
  const auto fail = [&](std::size_t line, const std::string& message) {
    return Error(path.string() + ":" + std::to_string(line) + ": " + message);
  };
  PackingFile file;
  std::array<std::size_t, 4> column{};  // of x, y, z, radius
  std::size_t width = 0;
  bool header = false;
  std::string text;
  for (std::size_t line = 1; std::getline(in, text); ++line) {
    const std::string_view content = trim(text);
    if (content.empty() || content.front() == '#') continue;
    const std::vector<std::string_view> fields = split(content);
    if (!header) {
      static const char* names[4] = {"x", "y", "z", "radius"};
      for (std::size_t k = 0; k < 4; ++k) {
        const auto it = std::find(fields.begin(), fields.end(), names[k]);
        if (it == fields.end())
          throw fail(line, std::string("the header must name the columns x, y, z and radius; it has no '") + names[k] +
                               "' (got \"" + std::string(content) + "\")");
        column[k] = static_cast<std::size_t>(it - fields.begin());
      }
      width = fields.size();
      header = true;
      continue;
    }
    if (fields.size() != width)
      throw fail(line, "expected " + std::to_string(width) + " comma-separated values like the header, got " +
                           std::to_string(fields.size()));
    double value[4];
    for (std::size_t k = 0; k < 4; ++k) {
      const std::string_view f = fields[column[k]];
      const auto r = std::from_chars(f.data(), f.data() + f.size(), value[k]);
      if (f.empty() || r.ec != std::errc() || r.ptr != f.data() + f.size() || !std::isfinite(value[k]))
        throw fail(line, "column " + std::to_string(column[k] + 1) + " is not a finite number: '" + std::string(f) + "'");
    }
    if (!(value[3] > 0)) throw fail(line, "radius must be > 0, got " + number_text(value[3]));
    file.centres.emplace_back(value[0], value[1], value[2]);
    file.radii.push_back(value[3]);
  }
  if (!header) throw Error("packing file '" + path.string() + "': no header line (x,y,z,radius)");
  if (file.centres.empty()) throw Error("packing file '" + path.string() + "': no spheres after the header");
  return file;
}

}  // namespace firn
