#pragma once
// Text in messages: numbers as a person would type them (shortest default stream form), and any
// text made one printable line.
#include <cstddef>
#include <sstream>
#include <string>

namespace rainflood::core {

/// 0.1 -> "0.1", 1e+12 -> "1e+12": the stream's default format, no trailing zeros.
inline std::string format_number(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

/// The length of the well-formed UTF-8 sequence that starts at text[i] (1 to 4 bytes), or 0 when
/// none does: no overlong forms, no surrogates, nothing past U+10FFFF (Unicode's table 3-7).
inline std::size_t utf8_sequence_at(const std::string& text, std::size_t i) {
  const auto b = static_cast<unsigned char>(text[i]);
  const std::size_t n = b < 0x80 ? 1 : (b >= 0xC2 && b <= 0xDF) ? 2 : (b >= 0xE0 && b <= 0xEF) ? 3 : (b >= 0xF0 && b <= 0xF4) ? 4 : 0;
  if (n == 0 || i + n > text.size()) return 0;
  for (std::size_t k = 1; k < n; ++k)
    if ((static_cast<unsigned char>(text[i + k]) & 0xC0) != 0x80) return 0;
  const auto second = static_cast<unsigned char>(text[i + (n > 1 ? 1 : 0)]);
  if ((b == 0xE0 && second < 0xA0) || (b == 0xED && second > 0x9F) || (b == 0xF0 && second < 0x90) || (b == 0xF4 && second > 0x8F)) return 0;
  return n;
}

/// True when `text` is UTF-8 without control characters (tab allowed): text that a TOML string and
/// a terminal line hold as it is.
inline bool is_plain_text(const std::string& text) {
  for (std::size_t i = 0; i < text.size();) {
    const auto b = static_cast<unsigned char>(text[i]);
    if ((b < 0x20 && b != '\t') || b == 0x7F) return false;
    const std::size_t n = utf8_sequence_at(text, i);
    if (n == 0) return false;
    i += n;
  }
  return true;
}

/// `text` as one printable line: line breaks as \n and \r, other control characters and bytes that
/// are not UTF-8 as \xNN; longer than `max_bytes`, its middle is cut out (" ... ").
inline std::string one_line(const std::string& text, std::size_t max_bytes = 2000) {
  static const char* hex = "0123456789abcdef";
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size();) {
    const auto b = static_cast<unsigned char>(text[i]);
    const std::size_t n = utf8_sequence_at(text, i);
    if (b == '\n') out += "\\n";
    else if (b == '\r') out += "\\r";
    else if (n == 0 || (b < 0x20 && b != '\t') || b == 0x7F) out += std::string("\\x") + hex[b >> 4] + hex[b & 15];
    else out.append(text, i, n);
    i += n == 0 ? 1 : n;
  }
  if (out.size() <= max_bytes) return out;
  // Cut on character boundaries: a UTF-8 continuation byte is 10xxxxxx.
  auto boundary = [&](std::size_t k) {
    while (k > 0 && k < out.size() && (static_cast<unsigned char>(out[k]) & 0xC0) == 0x80) --k;
    return k;
  };
  const std::size_t head = boundary(max_bytes * 2 / 3);
  const std::size_t tail = boundary(out.size() - max_bytes / 3);
  return out.substr(0, head) + " ... " + out.substr(tail);
}

}  // namespace rainflood::core
