#pragma once
// Binary streams for checkpoints: the exact bytes of doubles and arrays, so a
// resumed run continues bit for bit. A reader throws firn::Error on a truncated
// or mismatched stream instead of reading past its end.
#include <firn/types.hpp>

#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace firn {

/// Types stored as their bytes: nothing owned on the heap (Eigen's fixed-size
/// vectors count, though their copy is user-provided).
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
  const std::string& bytes() const { return bytes_; }
  std::string& bytes() { return bytes_; }

 private:
  std::string bytes_;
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
  bool at_end() const { return at_ == bytes_.size(); }
  std::size_t position() const { return at_; }
  [[noreturn]] void fail(const std::string& why) const {
    throw Error(what_ + ": unreadable checkpoint (" + why + " at byte " + std::to_string(at_) + ")");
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
};

}  // namespace firn
