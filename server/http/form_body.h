// application/x-www-form-urlencoded text, as HTML forms post it and as a URL's query string is.
#ifndef SERVER_HTTP_FORM_BODY_H_
#define SERVER_HTTP_FORM_BODY_H_

#include <optional>
#include <string>
#include <string_view>

namespace scalestudy::http {

// The first value of `name` in `text` ("a=1&token=x%2By+z"), percent-decoded with '+' as a
// space; nullopt when there is none. A malformed escape is kept as it is.
std::optional<std::string> FormField(std::string_view text, std::string_view name);

}  // namespace scalestudy::http

#endif  // SERVER_HTTP_FORM_BODY_H_
