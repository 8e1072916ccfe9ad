// The study engine without HTTP, for tests of the service itself: a shipped protocol, its
// trajectory set, a temporary database and a fixed secret, and answers for every step kind.
#ifndef TESTS_SERVER_ENGINE_HARNESS_H_
#define TESTS_SERVER_ENGINE_HARNESS_H_

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "study/engine.h"
#include "test_study.h"

namespace scalestudy::testing {

class EngineHarness {
 public:
  // Serves `protocol` (min_answer_ms 0 unless given) on a fresh database in a temporary folder.
  explicit EngineHarness(study::Protocol protocol, const std::string& name = "engine")
      : protocol_(std::move(protocol)), dir_(TempDir(name)) {
    Restart();
  }
  ~EngineHarness() {
    engine_.reset();
    std::filesystem::remove_all(dir_);
  }

  // A new engine on the same database, as after a server restart: sessions are read from it.
  // `log`: the engine's log of failures (EngineOptions::log).
  void Restart(std::function<void(const std::string&)> log = nullptr) {
    engine_.reset();
    engine_ = study::StudyEngine::Create(protocol_, SetFor(protocol_),
                                         {.database = database_path(),
                                          .secret_key = "0123456789abcdef0123456789abcdef",
                                          .log = std::move(log)})
                  .value();
  }

  study::StudyEngine& engine() { return *engine_; }
  const study::Protocol& protocol() const { return protocol_; }
  std::string database_path() const { return dir_ + "/study.sqlite3"; }

  // A new participant's token.
  std::string Register() {
    return engine_->CreateParticipant(nlohmann::json::object(), "harness").value().token;
  }

  // A valid answer to `step` (its JSON as the engine presents it): consent given, every form
  // field filled, the quiz right, a query answered `value`, a rating of 3.
  nlohmann::json AnswerFor(const nlohmann::json& step, double value = 0.0) const {
    using nlohmann::json;
    const std::string kind = step["kind"];
    if (kind == "consent") return {{"response", {{"consent", true}}}};
    if (kind == "instructions") return {{"response", json::object()}};
    if (kind == "quiz") {
      json answers = json::object();
      for (const auto& q : protocol_.quiz) answers[q.id] = q.correct;
      return {{"response",
               {{"attempt", step["quiz"]["attempts"].get<int>() + 1}, {"answers", answers}}}};
    }
    if (kind == "form" || kind == "survey") {
      json response = json::object();
      for (const auto& f : step[kind]["fields"]) {
        const std::string type = f["type"];
        if (type == "choice") response[f["id"].get<std::string>()] = f["options"][0];
        if (type == "likert") response[f["id"].get<std::string>()] = 1;
        if (type == "text") response[f["id"].get<std::string>()] = "x";
        if (type == "number") response[f["id"].get<std::string>()] = f["min"];
      }
      return {{"response", response}};
    }
    if (kind == "query") {
      const double epsilon = step["query"]["feedback"]["epsilon"];
      return {{"response", {{"value", epsilon >= 1 ? std::round(value) : value}}},
              {"meta", {{"rt_ms", 1500}}}};
    }
    if (kind == "rating") return {{"response", {{"rating", 3}}}};
    return json::object();
  }

 private:
  study::Protocol protocol_;
  std::string dir_;
  std::unique_ptr<study::StudyEngine> engine_;
};

// The protocol with no answer floor: the harness answers at once.
inline study::Protocol WithoutAnswerFloor(study::Protocol protocol) {
  protocol.min_answer_ms = 0;
  return protocol;
}

}  // namespace scalestudy::testing

#endif  // TESTS_SERVER_ENGINE_HARNESS_H_
