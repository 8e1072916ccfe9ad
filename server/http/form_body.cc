#include "http/form_body.h"

#include <algorithm>

#include "http/message.h"

namespace scalestudy::http {

std::optional<std::string> FormField(std::string_view text, std::string_view name) {
  size_t at = 0;
  while (at <= text.size()) {
    const size_t end = std::min(text.find('&', at), text.size());
    const std::string_view pair = text.substr(at, end - at);
    const size_t equals = pair.find('=');
    if (PercentDecode(pair.substr(0, equals), true) == name)
      return equals == std::string_view::npos ? "" : PercentDecode(pair.substr(equals + 1), true);
    at = end + 1;
  }
  return std::nullopt;
}

}  // namespace scalestudy::http
