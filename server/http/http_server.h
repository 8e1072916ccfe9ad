// The event-driven HTTP/1.1 server under the study's routes, on Boost.Beast / Boost.Asio: a fixed
// number of I/O threads multiplex every connection (no thread per connection, no polling while
// idle); handlers that may block run on a separate worker pool (router.h).
//
// Limits, enforced while reading and before anything is buffered beyond them:
// - the request line and headers together: at most max_header_bytes (431), at most
//   max_header_count headers (431);
// - a body: at most max_body_bytes whether framed by Content-Length (413 before it is read),
//   chunked (413 once it passes the limit) or neither (a POST/PUT/PATCH without a length: 411);
// - request bodies held in memory by all connections together: at most body_memory_bytes; a
//   connection beyond it waits (reads nothing) until others are done;
// - a request's headers and body must arrive within request_deadline of its first byte, else the
//   connection is closed; an idle keep-alive connection is closed after keep_alive_timeout;
// - at most max_connections open: beyond it a new connection gets 503 and is closed (logged at
//   most once a minute).
#ifndef SERVER_HTTP_HTTP_SERVER_H_
#define SERVER_HTTP_HTTP_SERVER_H_

#include <chrono>
#include <cstddef>
#include <functional>
#include <memory>
#include <string>

#include "base/status.h"
#include "http/message.h"
#include "http/router.h"

namespace scalestudy::http {

struct HttpServerOptions {
  int io_threads = 0;       // 0: one per core
  int worker_threads = 16;  // for RunOn::kWorkers handlers
  std::size_t max_header_bytes = 16 * 1024;
  std::size_t max_header_count = 64;
  std::size_t max_body_bytes = 64 * 1024;
  std::size_t body_memory_bytes = 16 * 1024 * 1024;
  std::chrono::milliseconds request_deadline{10'000};
  std::chrono::milliseconds keep_alive_timeout{5'000};
  // A write that makes no progress for this long closes the connection (a slow phone may take
  // longer than this for a whole video; each chunk must move within it).
  std::chrono::milliseconds write_timeout{30'000};
  int max_connections = 20'000;
  int max_requests_per_connection = 1'000;
  // Added to every response unless the handler set the same header.
  HeaderList default_headers;
  // After each response is sent: the request, its status and the time from its first byte.
  std::function<void(const Request&, int status, double milliseconds)> request_log;
  // Conditions an operator should see (the connection cap reached), at most once a minute each.
  std::function<void(const std::string&)> notice;
};

class HttpServer {
 public:
  HttpServer(const Router& router, HttpServerOptions options);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  // Listens on host:port (port 0: an ephemeral port); returns the port.
  base::StatusOr<int> Bind(const std::string& host, int port);
  // Serves on the I/O threads (this one among them) until Stop(); returns once they and the
  // workers are done.
  void Run();
  // From any thread, once: stops accepting, closes idle connections, lets requests in flight
  // finish and be answered (at most `grace`), then makes Run() return.
  void Stop(std::chrono::milliseconds grace = std::chrono::seconds(10));

  // Connections open now (for tests and the load report).
  int open_connections() const;

  class Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace scalestudy::http

#endif  // SERVER_HTTP_HTTP_SERVER_H_
