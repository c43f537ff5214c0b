// A JSON writer into a caller-provided buffer, for the real-time side (histograms and state written
// by the flight daemon while it runs, where nothing may allocate). Desk tools use nlohmann::json.
// On overflow the output is cut, ok() turns false and the buffer still holds a terminated string.
//
// Time: O(output). Memory: the caller's buffer and a 32-level nesting stack.
#pragma once

#include <cstddef>
#include <cstdint>

namespace tape::rt {

class JsonWriter {
 public:
  JsonWriter(char* buf, std::size_t cap);

  JsonWriter& begin_object();
  JsonWriter& end_object();
  JsonWriter& begin_array();
  JsonWriter& end_array();
  JsonWriter& key(const char* k);
  JsonWriter& value(const char* s);
  JsonWriter& value(double v);  // non-finite values are written as null
  JsonWriter& value(std::int64_t v);
  JsonWriter& value(std::uint64_t v);
  JsonWriter& value(int v) { return value(static_cast<std::int64_t>(v)); }
  JsonWriter& value(unsigned v) { return value(static_cast<std::uint64_t>(v)); }
  JsonWriter& value(bool v);
  template <typename V>
  JsonWriter& field(const char* k, V v) {
    return key(k).value(v);
  }

  bool ok() const { return ok_ && depth_ == 0; }
  const char* c_str() const { return buf_; }
  std::size_t size() const { return len_; }

 private:
  void separator();
  void raw(const char* s, std::size_t n);
  void raw(const char* s);
  void push(char closer);
  void pop(char closer);

  char* buf_;
  std::size_t cap_;
  std::size_t len_ = 0;
  bool ok_ = true;
  bool after_key_ = false;
  int depth_ = 0;
  bool has_item_[32]{};
  char closer_[32]{};
};

}  // namespace tape::rt
