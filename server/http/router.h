// The routes of a server: method + path pattern -> handler, and where the handler runs. The
// event loop (http_server.h) must never block, so every handler that may wait (the database, the
// learner, a participant's lock) runs on the worker pool; only handlers that answer from memory or
// open a file run on the I/O thread.
#ifndef SERVER_HTTP_ROUTER_H_
#define SERVER_HTTP_ROUTER_H_

#include <functional>
#include <string>
#include <vector>

#include "http/message.h"

namespace scalestudy::http {

enum class RunOn { kIoThread, kWorkers };

using Handler = std::function<void(const Request&, Response&)>;

class Router {
 public:
  // `pattern` must match the whole (decoded) path; its groups become Request::captures.
  void Get(const std::string& pattern, Handler handler, RunOn run_on = RunOn::kWorkers);
  void Post(const std::string& pattern, Handler handler, RunOn run_on = RunOn::kWorkers);
  void Delete(const std::string& pattern, Handler handler, RunOn run_on = RunOn::kWorkers);
  // Runs before the route's handler, where it runs; returning true answers the request (the route
  // is not called).
  void SetPreRouting(std::function<bool(const Request&, Response&)> hook);
  // Fills the body of a 4xx/5xx answer that has none (also of 404 for no route).
  void SetErrorBody(std::function<void(const Request&, Response&)> fill);

  // The route for a request (HEAD as GET), with its captures written to `request`; null: none.
  struct Route;
  const Route* Find(Request& request) const;
  // Where the route found for this request runs (no route: the I/O thread).
  static RunOn WhereToRun(const Route* route);
  // The whole answer: pre-routing, the route's handler (404 without one), a 500 if it throws,
  // the error body.
  void Handle(const Route* route, const Request& request, Response& response) const;

  struct Route {
    std::string method;
    // Whether the pattern matches the whole path; if so, fills the captures (router.cc).
    std::function<bool(const std::string& path, std::vector<std::string>& captures)> match;
    Handler handler;
    RunOn run_on;
  };

 private:
  void Add(std::string method, const std::string& pattern, Handler handler, RunOn run_on);

  std::vector<Route> routes_;
  std::function<bool(const Request&, Response&)> pre_routing_;
  std::function<void(const Request&, Response&)> error_body_;
};

}  // namespace scalestudy::http

#endif  // SERVER_HTTP_ROUTER_H_
