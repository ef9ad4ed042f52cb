#pragma once
// Binary streams for checkpoints: the exact bytes of doubles and arrays, so a
// resumed run continues bit for bit. A reader throws firn::Error on a truncated
// or mismatched stream instead of reading past its end. Sections carry a checksum
// (CRC-32C) of their bytes, so a damaged file is refused, naming the section.
#include <firn/types.hpp>

#include <array>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace firn {

/// Types stored as their bytes: nothing owned on the heap (Eigen's fixed-size
/// vectors count, though their copy is user-provided).
namespace detail {
/// CRC-32C (Castagnoli) tables for slicing by 8: eight bytes a step, without a library.
constexpr std::array<std::array<std::uint32_t, 256>, 8> crc32c_tables() {
  std::array<std::array<std::uint32_t, 256>, 8> t{};
  for (std::uint32_t n = 0; n < 256; ++n) {
    std::uint32_t c = n;
    for (int k = 0; k < 8; ++k) c = c & 1 ? (c >> 1) ^ 0x82F63B78u : c >> 1;
    t[0][n] = c;
  }
  for (std::uint32_t n = 0; n < 256; ++n)
    for (std::size_t k = 1; k < 8; ++k) t[k][n] = (t[k - 1][n] >> 8) ^ t[0][t[k - 1][n] & 0xFF];
  return t;
}
inline constexpr auto crc32c_table = crc32c_tables();
}  // namespace detail

/// CRC-32C of `n` bytes, continuing `crc` (0 to start): crc32c("123456789") is 0xE3069283.
inline std::uint32_t crc32c(const void* data, std::size_t n, std::uint32_t crc = 0) {
  const auto& t = detail::crc32c_table;
  const auto* p = static_cast<const unsigned char*>(data);
  crc = ~crc;
  for (; n >= 8; n -= 8, p += 8) {
    std::uint32_t lo, hi;
    std::memcpy(&lo, p, 4);
    std::memcpy(&hi, p + 4, 4);
    lo ^= crc;  // little-endian, as every machine Firn runs on
    crc = t[7][lo & 0xFF] ^ t[6][(lo >> 8) & 0xFF] ^ t[5][(lo >> 16) & 0xFF] ^ t[4][lo >> 24] ^ t[3][hi & 0xFF] ^
          t[2][(hi >> 8) & 0xFF] ^ t[1][(hi >> 16) & 0xFF] ^ t[0][hi >> 24];
  }
  for (; n > 0; --n, ++p) crc = (crc >> 8) ^ t[0][(crc ^ *p) & 0xFF];
  return ~crc;
}

template <class T>
concept PlainBytes = std::is_trivially_destructible_v<T> && std::is_standard_layout_v<T> && !std::is_pointer_v<T>;

class StateWriter {
 public:
  template <PlainBytes T>
  void value(const T& x) {
    bytes_.append(reinterpret_cast<const char*>(&x), sizeof x);
  }
  template <PlainBytes T, class Allocator>
  void array(const std::vector<T, Allocator>& v) {
    value<std::uint64_t>(v.size());
    if (!v.empty()) bytes_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  void text(std::string_view s) {
    value<std::uint64_t>(s.size());
    bytes_.append(s.data(), s.size());
  }
  /// A named marker: the reader checks it, so a layout change is an error, not garbage.
  void tag(std::string_view name) { text(name); }
  /// Starts a section named `name`: what is written until end_section() is stored with
  /// its length and a CRC-32C, which StateReader::section checks before reading any of it.
  void section(std::string_view name) {
    if (section_start_ != none) throw Error("StateWriter: section '" + std::string(name) + "' inside another");
    tag("section " + std::string(name));
    value<std::uint64_t>(0);  // the length, filled in by end_section
    section_start_ = bytes_.size();
  }
  void end_section() {
    if (section_start_ == none) throw Error("StateWriter: end_section without a section");
    const std::uint64_t length = bytes_.size() - section_start_;
    std::memcpy(bytes_.data() + section_start_ - sizeof length, &length, sizeof length);
    value<std::uint32_t>(crc32c(bytes_.data() + section_start_, length));
    section_start_ = none;
  }
  const std::string& bytes() const { return bytes_; }
  std::string& bytes() { return bytes_; }

 private:
  static constexpr std::size_t none = static_cast<std::size_t>(-1);
  std::string bytes_;
  std::size_t section_start_ = none;
};

class StateReader {
 public:
  /// `what` names the stream in messages (the checkpoint file).
  StateReader(std::string_view bytes, std::string what) : bytes_(bytes), what_(std::move(what)) {}
  template <PlainBytes T>
  T value() {
    T x;
    std::memcpy(static_cast<void*>(&x), take(sizeof x), sizeof x);
    return x;
  }
  template <PlainBytes T>
  void value(T& x) { x = value<T>(); }
  template <PlainBytes T, class Allocator>
  void array(std::vector<T, Allocator>& v) {
    const auto n = value<std::uint64_t>();
    if (n > (bytes_.size() - at_) / (sizeof(T) > 0 ? sizeof(T) : 1)) fail("an array longer than the file");
    v.resize(n);
    if (n > 0) std::memcpy(static_cast<void*>(v.data()), take(n * sizeof(T)), n * sizeof(T));
  }
  std::string text() {
    const auto n = value<std::uint64_t>();
    if (n > bytes_.size() - at_) fail("a text longer than the file");
    return std::string(take(n), n);
  }
  void tag(std::string_view name) {
    const std::string got = text();
    if (got != name) fail("'" + got + "' where '" + std::string(name) + "' was expected");
  }
  /// Enters the section `name` (see StateWriter::section): throws Error naming it when
  /// its checksum does not match its bytes (a damaged file) before any of it is read.
  void section(std::string_view name) {
    tag("section " + std::string(name));
    const auto length = value<std::uint64_t>();
    const std::string what = "section '" + std::string(name) + "'";
    if (length > bytes_.size() - at_ || bytes_.size() - at_ - length < sizeof(std::uint32_t))
      damaged(what + " is longer than the file");
    std::uint32_t stored;
    std::memcpy(&stored, bytes_.data() + at_ + length, sizeof stored);
    if (crc32c(bytes_.data() + at_, length) != stored) damaged(what + " does not match its checksum");
    section_end_ = at_ + length;
    section_name_ = name;
  }
  /// Leaves the section: everything in it must have been read.
  void end_section() {
    if (at_ != section_end_) fail("section '" + section_name_ + "' holds other data than this Firn reads");
    at_ += sizeof(std::uint32_t);
  }
  /// Checks every section from here on (their checksums) up to the tag `end`, which must
  /// end the stream; throws Error naming the first damaged one.
  void check_sections(std::string_view end) {
    for (;;) {
      const std::size_t start = at_;
      const std::string name = text();
      if (name == end && at_end()) return;
      if (name.rfind("section ", 0) != 0) fail("'" + name + "' where a section or '" + std::string(end) + "' was expected");
      at_ = start;
      section(std::string_view(name).substr(8));
      at_ = section_end_;
      end_section();
    }
  }
  bool at_end() const { return at_ == bytes_.size(); }
  std::size_t position() const { return at_; }
  [[noreturn]] void fail(const std::string& why) const {
    throw Error(what_ + ": unreadable checkpoint (" + why + " at byte " + std::to_string(at_) + ")");
  }
  [[noreturn]] void damaged(const std::string& why) const {
    throw Error(what_ + ": damaged checkpoint: " + why +
                " (the file was changed after it was written); cannot resume from it");
  }

 private:
  const char* take(std::size_t n) {
    if (n > bytes_.size() - at_) fail("it ends early");
    const char* p = bytes_.data() + at_;
    at_ += n;
    return p;
  }
  std::string_view bytes_;
  std::size_t at_ = 0;
  std::string what_;
  std::size_t section_end_ = 0;
  std::string section_name_;
};

}  // namespace firn
