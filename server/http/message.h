// One HTTP request and its response as the routes see them, independent of the library that read
// and writes them (http_server.h): the routes of study_server.cc are plain functions of these.
#ifndef SERVER_HTTP_MESSAGE_H_
#define SERVER_HTTP_MESSAGE_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace scalestudy::http {

using HeaderList = std::vector<std::pair<std::string, std::string>>;

struct Request {
  std::string method;  // as sent; HEAD is routed as GET and answered without a body
  std::string target;  // as sent: path and query string
  std::string path;    // the target before '?', percent-decoded
  std::string query;   // after '?', as sent
  HeaderList headers;  // in the order sent; names compared case-insensitively
  std::string body;
  std::string remote_address;
  // The route pattern's groups: captures[0] is the whole path, then one per group.
  std::vector<std::string> captures;

  // The first value of header `name`, or "".
  std::string Header(std::string_view name) const;
  bool HasHeader(std::string_view name) const;
  // The first value of query parameter `name`, percent- and '+'-decoded, or "".
  std::string QueryParam(std::string_view name) const;
};

// A file descriptor closed by its destructor.
class UniqueFd {
 public:
  UniqueFd() = default;
  explicit UniqueFd(int fd) : fd_(fd) {}
  UniqueFd(UniqueFd&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}
  UniqueFd& operator=(UniqueFd&& other) noexcept;
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;
  ~UniqueFd();
  int get() const { return fd_; }

 private:
  int fd_ = -1;
};

// Bytes [first, first + length) of an open file, sent in chunks as the client takes them.
struct FileSlice {
  UniqueFd file;
  std::uint64_t first = 0;
  std::uint64_t length = 0;
};

struct Response {
  int status = 200;
  HeaderList headers;
  std::string body;               // unless `file` is set
  std::optional<FileSlice> file;  // the body, streamed from disk

  // Replaces every value of header `name` with `value`.
  void SetHeader(std::string_view name, std::string value);
  // Adds a value (Set-Cookie may come several times).
  void AddHeader(std::string name, std::string value);
  bool HasHeader(std::string_view name) const;
  std::string Header(std::string_view name) const;
  void SetContent(std::string content, std::string content_type);
  void SetRedirect(std::string location, int status = 302);
  // Whether a body was given (text or file).
  bool HasBody() const { return !body.empty() || file.has_value(); }
};

// The API's error body: {"error": {"field": <field>, "message": <message>}} (docs/api.md).
std::string ErrorBody(const std::string& field, const std::string& message);

// ASCII case-insensitive equality, as header names compare.
bool EqualsIgnoringCase(std::string_view a, std::string_view b);
// %XX escapes decoded (invalid ones kept as sent); with `plus_is_space`, '+' becomes ' '.
std::string PercentDecode(std::string_view text, bool plus_is_space);

}  // namespace scalestudy::http

#endif  // SERVER_HTTP_MESSAGE_H_
