#include "http/byte_range.h"

#include <charconv>

namespace scalestudy::http {
namespace {

bool ParseNumber(std::string_view text, std::uint64_t& out) {
  if (text.empty()) return false;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), out);
  return error == std::errc() && end == text.data() + text.size();
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

}  // namespace

ByteRange ParseByteRange(std::string_view header, std::uint64_t size) {
  header = Trim(header);
  constexpr std::string_view kPrefix = "bytes=";
  if (header.substr(0, kPrefix.size()) != kPrefix) return {};
  const std::string_view spec = Trim(header.substr(kPrefix.size()));
  if (spec.find(',') != std::string_view::npos) return {};
  const size_t dash = spec.find('-');
  if (dash == std::string_view::npos) return {};
  const std::string_view first_text = Trim(spec.substr(0, dash));
  const std::string_view last_text = Trim(spec.substr(dash + 1));
  std::uint64_t first = 0, last = 0;
  if (first_text.empty()) {  // suffix: the last n bytes
    if (!ParseNumber(last_text, last)) return {};
    if (last == 0 || size == 0) return {ByteRange::Kind::kUnsatisfiable};
    return {ByteRange::Kind::kPartial, size - std::min(last, size), size - 1};
  }
  if (!ParseNumber(first_text, first)) return {};
  if (last_text.empty()) {
    last = size == 0 ? 0 : size - 1;
  } else if (!ParseNumber(last_text, last) || last < first) {
    return {};
  }
  if (first >= size) return {ByteRange::Kind::kUnsatisfiable};
  return {ByteRange::Kind::kPartial, first, std::min(last, size - 1)};
}

}  // namespace scalestudy::http
