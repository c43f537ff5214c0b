#include "tape/rt/json_writer.h"

#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace tape::rt {

JsonWriter::JsonWriter(char* buf, std::size_t cap) : buf_(buf), cap_(cap) {
  if (cap_ > 0) buf_[0] = '\0';
  else ok_ = false;
}

void JsonWriter::raw(const char* s, std::size_t n) {
  if (!ok_) return;
  if (len_ + n + 1 > cap_) {
    ok_ = false;
    return;
  }
  std::memcpy(buf_ + len_, s, n);
  len_ += n;
  buf_[len_] = '\0';
}

void JsonWriter::raw(const char* s) { raw(s, std::strlen(s)); }

void JsonWriter::separator() {
  if (after_key_) {
    after_key_ = false;
    return;
  }
  if (depth_ > 0) {
    if (has_item_[depth_ - 1]) raw(",", 1);
    has_item_[depth_ - 1] = true;
  }
}

void JsonWriter::push(char closer) {
  if (depth_ == 32) {
    ok_ = false;
    return;
  }
  closer_[depth_] = closer;
  has_item_[depth_] = false;
  ++depth_;
}

void JsonWriter::pop(char closer) {
  if (depth_ == 0 || closer_[depth_ - 1] != closer) {
    ok_ = false;
    return;
  }
  --depth_;
  raw(&closer, 1);
}

JsonWriter& JsonWriter::begin_object() {
  separator();
  raw("{", 1);
  push('}');
  return *this;
}
JsonWriter& JsonWriter::end_object() {
  pop('}');
  return *this;
}
JsonWriter& JsonWriter::begin_array() {
  separator();
  raw("[", 1);
  push(']');
  return *this;
}
JsonWriter& JsonWriter::end_array() {
  pop(']');
  return *this;
}

JsonWriter& JsonWriter::key(const char* k) {
  value(k);
  raw(":", 1);
  after_key_ = true;
  return *this;
}

JsonWriter& JsonWriter::value(const char* s) {
  separator();
  raw("\"", 1);
  for (const char* p = s ? s : ""; *p; ++p) {
    const unsigned char c = static_cast<unsigned char>(*p);
    if (c == '"' || c == '\\') {
      const char e[2] = {'\\', static_cast<char>(c)};
      raw(e, 2);
    } else if (c < 0x20) {
      char e[8];
      std::snprintf(e, sizeof e, "\\u%04x", c);
      raw(e);
    } else {
      raw(p, 1);
    }
  }
  raw("\"", 1);
  return *this;
}

JsonWriter& JsonWriter::value(double v) {
  separator();
  if (!std::isfinite(v)) {
    raw("null");
    return *this;
  }
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", v);
  raw(b);
  return *this;
}

JsonWriter& JsonWriter::value(std::int64_t v) {
  separator();
  char b[24];
  std::snprintf(b, sizeof b, "%" PRId64, v);
  raw(b);
  return *this;
}

JsonWriter& JsonWriter::value(std::uint64_t v) {
  separator();
  char b[24];
  std::snprintf(b, sizeof b, "%" PRIu64, v);
  raw(b);
  return *this;
}

JsonWriter& JsonWriter::value(bool v) {
  separator();
  raw(v ? "true" : "false");
  return *this;
}

}  // namespace tape::rt
