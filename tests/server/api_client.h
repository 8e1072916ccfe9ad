// A JSON API client for the server tests (docs/api.md): requests and replies as JSON, and a valid
// answer to any step.
#ifndef TESTS_SERVER_API_CLIENT_H_
#define TESTS_SERVER_API_CLIENT_H_

#include <nlohmann/json.hpp>
#include <string>

#include "test_server.h"

namespace scalestudy::testing {

struct Reply {
  int status = 0;
  nlohmann::json body;
  httplib::Headers headers;
};

class Api {
 public:
  explicit Api(const std::string& url) : client_(url) {}
  Reply Get(const std::string& path, const httplib::Headers& headers = {}) {
    return Wrap(client_.Get(path, headers));
  }
  Reply Post(const std::string& path, const std::string& body) {
    return Wrap(client_.Post(path, body, "application/json"));
  }
  Reply Post(const std::string& path, const nlohmann::json& body) {
    return Post(path, body.dump());
  }
  httplib::Result Raw(const std::string& path, const httplib::Headers& headers = {}) {
    return client_.Get(path, headers);
  }

 private:
  Reply Wrap(httplib::Result result) {
    if (!result) return {-1, nullptr, {}};
    return {result->status, nlohmann::json::parse(result->body, nullptr, false), result->headers};
  }
  httplib::Client client_;
};

// A valid answer to `step` of `protocol` (quiz answered correctly, queries at the slider start).
inline nlohmann::json ValidAnswer(const study::Protocol& protocol, const nlohmann::json& step,
                                  double value = 0.0) {
  const std::string kind = step["kind"];
  if (kind == "consent") return {{"response", {{"consent", true}}}};
  if (kind == "instructions") return {{"response", nlohmann::json::object()}};
  if (kind == "quiz") {
    nlohmann::json answers;
    for (const auto& q : protocol.quiz) answers[q.id] = q.correct;
    return {
        {"response", {{"attempt", step["quiz"]["attempts"].get<int>() + 1}, {"answers", answers}}}};
  }
  if (kind == "form" || kind == "survey") {
    nlohmann::json response = nlohmann::json::object();
    for (const auto& f : step[kind]["fields"]) {
      if (f["type"] == "choice") response[f["id"]] = f["options"][0];
      if (f["type"] == "likert") response[f["id"]] = 3;
      if (f["type"] == "number") response[f["id"]] = f["min"];
      if (f["type"] == "text") response[f["id"]] = "fine";
    }
    return {{"response", response}};
  }
  if (kind == "rating") return {{"response", {{"rating", 4}}}};
  return {{"response", {{"value", value}}}, {"meta", {{"rt_ms", 1234}, {"moved", true}}}};
}

}  // namespace scalestudy::testing

#endif  // TESTS_SERVER_API_CLIENT_H_
