#include "bot/study_bot.h"

#include <httplib.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <thread>

#include "learner/rng.h"
#include "learner/simulated_user.h"
#include "learner/slider_scale.h"

namespace scalestudy::bot {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

struct Recorder {
  std::mutex mutex;
  BotReport* report;
  void Latency(const std::string& route, double ms) {
    std::lock_guard lock(mutex);
    report->latencies[route].ms.push_back(ms);
  }
  void Error(const std::string& what) {
    std::lock_guard lock(mutex);
    ++report->errors[what];
  }
};

// One participant's HTTP conversation.
class Player {
 public:
  Player(const BotOptions& options, const learner::TrajectorySet& set, Recorder& recorder,
         int index)
      : options_(options),
        set_(set),
        recorder_(recorder),
        rng_(learner::DeriveSeed(options.seed, {static_cast<std::uint64_t>(index)})) {
    clients_.push_back(std::make_unique<httplib::Client>(options.url));
    for (const std::string& url : options.bounce_urls)
      clients_.push_back(std::make_unique<httplib::Client>(url));
    for (auto& client : clients_) {
      client->set_keep_alive(true);
      client->set_tcp_nodelay(true);  // as browsers do; else Nagle delays each body by 40 ms
      client->set_read_timeout(60);
    }
    run_.index = index;
    run_.w_true = rng_.UnitVector(set.dimension());
    run_.alpha = options.alpha_min + (1.0 - options.alpha_min) * rng_.Uniform();
    if (!options.alphas.empty())
      run_.alpha = options.alphas[static_cast<size_t>(index) % options.alphas.size()];
  }

  BotRun Play() {
    json created;
    json body = {
        {"prolific_pid", "bot-" + std::to_string(options_.seed) + "-" + std::to_string(run_.index)},
        {"label", "bot"}};
    if (!options_.preview_key.empty()) body["preview"] = options_.preview_key;
    if (!Request("create", "POST", "/api/studies/" + options_.study + "/participants", body.dump(),
                 created, {200, 201}))
      return run_;
    run_.token = created["token"];
    json step;
    if (!Request("step", "GET", "/api/participants/" + run_.token + "/step", "", step, {200}))
      return run_;
    const learner::SimulatedUser user(set_, run_.w_true, run_.alpha, options_.sigma);
    while (true) {
      const auto received = Clock::now();
      run_.kinds.push_back(step["kind"]);
      if (step["kind"] == "complete") {
        run_.completed = true;
        return run_;
      }
      if (step["kind"] == "query")
        run_.queries.emplace_back(step["query"]["a"]["id"], step["query"]["b"]["id"]);
      if (options_.max_steps >= 0 && run_.steps >= options_.max_steps) return run_;
      // Like a participant: think, and never answer a query sooner than the server takes answers
      // (its min_answer_ms after serving the query, which was before we received it).
      auto answer_at = received + std::chrono::milliseconds(options_.think_ms);
      if (step["kind"] == "query")
        answer_at =
            std::max(answer_at,
                     received + std::chrono::milliseconds(step["query"].value("min_answer_ms", 0)));
      std::this_thread::sleep_until(answer_at);
      const json answer = Answer(step, user);
      json reply;
      std::string route = "answer/" + step["kind"].get<std::string>();
      if (step["kind"] == "query") route += "/" + step["query"]["block"]["role"].get<std::string>();
      if (!Request(route, "POST",
                   "/api/participants/" + run_.token + "/steps/" + step["id"].get<std::string>(),
                   answer.dump(), reply, {200}))
        return run_;
      ++run_.steps;
      Acknowledgement acknowledged{step["id"], step["kind"]};
      if (step["kind"] == "quiz") {
        acknowledged.quiz_attempt = answer["response"]["attempt"];
        acknowledged.completed_step = reply.value("correct", false);
        if (!acknowledged.completed_step) last_quiz_ = answer;
      }
      run_.acknowledged.push_back(std::move(acknowledged));
      step = reply["next"];
    }
  }

 private:
  json Answer(const json& step, const learner::SimulatedUser& user) {
    const std::string kind = step["kind"];
    if (kind == "consent") return {{"response", {{"consent", true}}}};
    if (kind == "instructions") return {{"response", json::object()}};
    if (kind == "quiz") return QuizAnswer(step["quiz"]);
    if (kind == "form") return {{"response", FormAnswer(step["form"]["fields"])}};
    if (kind == "survey") return {{"response", FormAnswer(step["survey"]["fields"])}};
    if (kind == "rating") {
      // Agrees more the better the shown trajectory is for w*: 1 .. 5 by its reward's rank.
      const learner::Vector rewards = set_.Rewards(run_.w_true);
      const int shown = set_.IndexOf(step["rating"]["trajectory"]["id"].get<std::string>());
      const double lo = rewards.minCoeff(), hi = rewards.maxCoeff();
      const int points = static_cast<int>(step["rating"]["labels"].size());
      const double relative = hi > lo ? (rewards[shown] - lo) / (hi - lo) : 1.0;
      return {
          {"response", {{"rating", 1 + static_cast<int>(std::lround(relative * (points - 1)))}}}};
    }
    // A query: the simulated user's answer on the block's scale (positive prefers A).
    const json& query = step["query"];
    const int p = set_.IndexOf(query["a"]["id"].get<std::string>());
    const int q = set_.IndexOf(query["b"]["id"].get<std::string>());
    const auto scale = learner::SliderScale::Scale(query["feedback"]["epsilon"].get<double>());
    const double value = scale.Level(user.AnswerLevel(p, q, scale, rng_));
    const double rounded = std::round(value * 1e9) / 1e9;
    return {{"response", {{"value", rounded}}},
            {"meta",
             {{"rt_ms", 1500 + rng_.UniformInt(3000)},
              {"slider_start", query["feedback"]["start"]},
              {"moved", true},
              {"replays", rng_.UniformInt(2)},
              {"client", "scalestudy-bot"}}}};
  }

  // Guesses, then changes the answers the server marked incorrect until the quiz passes.
  json QuizAnswer(const json& quiz) {
    json answers = json::object();
    for (const auto& question : quiz["questions"]) {
      const std::string id = question["id"];
      int choice = 0;
      if (!last_quiz_.is_null()) {
        choice = last_quiz_["response"]["answers"][id].get<int>();
        for (const auto& wrong : quiz["incorrect"])
          if (wrong == id) choice = (choice + 1) % static_cast<int>(question["options"].size());
      }
      answers[id] = choice;
    }
    return {{"response", {{"attempt", quiz["attempts"].get<int>() + 1}, {"answers", answers}}}};
  }

  json FormAnswer(const json& fields) {
    json out = json::object();
    for (const auto& field : fields) {
      const std::string type = field["type"];
      if (type == "choice") {
        out[field["id"]] =
            field["options"][rng_.UniformInt(static_cast<int>(field["options"].size()))];
      } else if (type == "likert") {
        out[field["id"]] = 1 + rng_.UniformInt(static_cast<int>(field["labels"].size()));
      } else if (type == "number") {
        out[field["id"]] = field["min"];
      } else {
        out[field["id"]] = "bot answer, with a comma, a \"quote\"\nand a new line";
      }
    }
    return out;
  }

  // For a 429 with Retry-After seconds (at most a minute, as the server's limits are per
  // minute): how long to wait.
  static std::optional<std::chrono::seconds> RetryAfter(const httplib::Response& response) {
    if (response.status != 429 || !response.has_header("Retry-After")) return std::nullopt;
    const std::string text = response.get_header_value("Retry-After");
    int seconds = -1;
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), seconds);
    if (error != std::errc() || end != text.data() + text.size() || seconds < 0 || seconds > 60)
      return std::nullopt;
    return std::chrono::seconds(seconds);
  }

  // Whether to try a request again after `failed` failed tries.
  bool KeepTrying(int failed) const {
    return options_.keep_trying ? options_.keep_trying(failed) : failed < options_.max_attempts;
  }

  // Sends a request, retrying connection failures and 503 with the identical body (the API is
  // idempotent) as long as KeepTrying says. True on one of the `ok` statuses.
  bool Request(const std::string& route, const std::string& method, const std::string& path,
               const std::string& body, json& reply, std::initializer_list<int> ok) {
    std::string last = "no answer";
    int attempt = 0;
    for (; attempt == 0 || KeepTrying(attempt); ++attempt) {
      const auto backoff = std::chrono::milliseconds(100 << std::min(attempt, 4));
      const auto start = Clock::now();
      httplib::Client& client = *clients_[next_client_++ % clients_.size()];
      auto result =
          method == "GET" ? client.Get(path) : client.Post(path, body, "application/json");
      const double ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
      if (!result) {
        last = "connection (" + httplib::to_string(result.error()) + ")";
        recorder_.Error(last);
        std::this_thread::sleep_for(backoff);
        continue;
      }
      recorder_.Latency(route, ms);
      if (std::find(ok.begin(), ok.end(), result->status) != ok.end()) {
        reply = json::parse(result->body, nullptr, false);
        if (!reply.is_discarded()) return true;
        recorder_.Error(route + ": invalid JSON");
        run_.error = route + ": the reply is not JSON";
        return false;
      }
      recorder_.Error(route + ": status " + std::to_string(result->status));
      if (result->status == 503 || result->status == 502 || result->status == 504) {
        last = "status " + std::to_string(result->status) + " " + result->body;
        std::this_thread::sleep_for(backoff);
        continue;
      }
      if (const auto wait = RetryAfter(*result)) {
        // Too many requests from this address (e.g. registrations per minute): wait as asked.
        last = "status 429 " + result->body;
        std::this_thread::sleep_for(*wait);
        continue;
      }
      run_.error =
          route + " " + path + ": status " + std::to_string(result->status) + " " + result->body;
      return false;
    }
    run_.error = route + " " + path + ": gave up after " + std::to_string(attempt) +
                 " attempts (last: " + last + ")";
    return false;
  }

  const BotOptions& options_;
  const learner::TrajectorySet& set_;
  Recorder& recorder_;
  std::vector<std::unique_ptr<httplib::Client>> clients_;  // url, then the bounce_urls
  size_t next_client_ = 0;
  learner::Rng rng_;
  BotRun run_;
  json last_quiz_;
};

}  // namespace

double RouteLatencies::Percentile(double p) const {
  if (ms.empty()) return 0.0;
  std::vector<double> sorted = ms;
  std::sort(sorted.begin(), sorted.end());
  const double rank = p / 100.0 * static_cast<double>(sorted.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(rank));
  const size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (rank - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

BotReport RunBots(const BotOptions& options, const learner::TrajectorySet& set) {
  BotReport report;
  report.runs.resize(static_cast<size_t>(std::max(0, options.participants)));
  Recorder recorder{{}, &report};
  std::atomic<int> next{0};
  const auto start = Clock::now();
  std::vector<std::thread> workers;
  for (int w = 0; w < std::max(1, options.concurrency); ++w) {
    workers.emplace_back([&] {
      for (int i = next++; i < options.participants; i = next++) {
        Player player(options, set, recorder, i);
        report.runs[static_cast<size_t>(i)] = player.Play();
      }
    });
  }
  for (auto& worker : workers) worker.join();
  report.wall_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  for (const auto& run : report.runs) report.completed += run.completed;
  return report;
}

std::string FormatReport(const BotReport& report) {
  std::ostringstream out;
  out << "completed " << report.completed << " of " << report.runs.size() << " participants in "
      << report.wall_seconds << " s\n";
  size_t requests = 0, answers = 0;
  for (const auto& [route, latencies] : report.latencies) {
    requests += latencies.ms.size();
    if (route.rfind("answer/", 0) == 0) answers += latencies.ms.size();
  }
  if (report.wall_seconds > 0) {
    char line[128];
    std::snprintf(line, sizeof(line), "throughput: %.1f requests/s, %.1f answers/s\n",
                  static_cast<double>(requests) / report.wall_seconds,
                  static_cast<double>(answers) / report.wall_seconds);
    out << line;
  }
  if (report.errors.empty()) out << "errors: none\n";
  for (const auto& [what, count] : report.errors) out << "error " << what << ": " << count << "\n";
  out << "route                    requests     p50 ms     p95 ms     p99 ms\n";
  for (const auto& [route, latencies] : report.latencies) {
    char line[128];
    std::snprintf(line, sizeof(line), "%-24s %8zu %10.1f %10.1f %10.1f\n", route.c_str(),
                  latencies.ms.size(), latencies.Percentile(50), latencies.Percentile(95),
                  latencies.Percentile(99));
    out << line;
  }
  for (const auto& run : report.runs) {
    if (!run.error.empty()) out << "participant " << run.index << ": " << run.error << "\n";
  }
  return out.str();
}

}  // namespace scalestudy::bot
