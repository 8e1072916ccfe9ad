#include "http/router.h"

#include <exception>
#include <memory>
#include <regex>

namespace scalestudy::http {

void Router::Add(std::string method, const std::string& pattern, Handler handler, RunOn run_on) {
  auto expression = std::make_shared<const std::regex>(pattern);
  auto match = [expression](const std::string& path, std::vector<std::string>& captures) {
    std::smatch groups;
    if (!std::regex_match(path, groups, *expression)) return false;
    captures.clear();
    for (const auto& group : groups) captures.push_back(group.str());
    return true;
  };
  routes_.push_back({std::move(method), std::move(match), std::move(handler), run_on});
}

void Router::Get(const std::string& pattern, Handler handler, RunOn run_on) {
  Add("GET", pattern, std::move(handler), run_on);
}
void Router::Post(const std::string& pattern, Handler handler, RunOn run_on) {
  Add("POST", pattern, std::move(handler), run_on);
}
void Router::Delete(const std::string& pattern, Handler handler, RunOn run_on) {
  Add("DELETE", pattern, std::move(handler), run_on);
}

void Router::SetPreRouting(std::function<bool(const Request&, Response&)> hook) {
  pre_routing_ = std::move(hook);
}

void Router::SetErrorBody(std::function<void(const Request&, Response&)> fill) {
  error_body_ = std::move(fill);
}

const Router::Route* Router::Find(Request& request) const {
  const std::string_view method =
      request.method == "HEAD" ? std::string_view("GET") : std::string_view(request.method);
  for (const Route& route : routes_) {
    if (route.method == method && route.match(request.path, request.captures)) return &route;
  }
  return nullptr;
}

RunOn Router::WhereToRun(const Route* route) {
  return route == nullptr ? RunOn::kIoThread : route->run_on;
}

void Router::Handle(const Route* route, const Request& request, Response& response) const {
  try {
    if (!pre_routing_ || !pre_routing_(request, response)) {
      if (route != nullptr)
        route->handler(request, response);
      else
        response.status = 404;
    }
  } catch (const std::exception&) {
    response = Response();
    response.status = 500;
    response.SetContent(ErrorBody("", "internal error"), "application/json");
  }
  if (response.status >= 400 && !response.HasBody() && error_body_) error_body_(request, response);
}

}  // namespace scalestudy::http
