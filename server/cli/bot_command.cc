#include <iostream>
#include <optional>

#include "bot/study_bot.h"
#include "cli/commands.h"
#include "cli/options.h"
#include "learner/trajectory_set.h"
#include "study/protocol.h"
#include "study/study_files.h"

namespace scalestudy {

int BotCommand(const std::vector<std::string>& args) {
  namespace po = boost::program_options;
  bot::BotOptions bot_options;
  std::string protocol_path, features;
  po::options_description options(
      "scalestudy bot: simulated participants playing a running study over HTTP");
  options.add_options()("help,h", "show this help")(
      "url", po::value(&bot_options.url)->default_value("http://127.0.0.1:8080"), "the server")(
      "study", po::value(&bot_options.study), "study id (default: the protocol's)")(
      "protocol", po::value(&protocol_path), "the study's protocol (for its trajectory set)")(
      "features", po::value(&features), "the study's features CSV (instead of --protocol)")(
      "participants", po::value(&bot_options.participants)->default_value(10), "how many")(
      "concurrency", po::value(&bot_options.concurrency)->default_value(1), "how many at once")(
      "seed", po::value(&bot_options.seed)->default_value(1), "seeds w*, alpha* and answers")(
      "sigma", po::value(&bot_options.sigma)->default_value(0.1), "the users' answer noise")(
      "think-ms", po::value(&bot_options.think_ms)->default_value(0), "pause before each answer");
  po::variables_map vm;
  if (auto exit_code = ParseOptions(args, options, vm, "scalestudy bot")) return *exit_code;
  auto fail = [](const std::string& message) {
    std::cerr << "scalestudy bot: " << message << "\n";
    return 2;
  };
  // The set as the server's learner sees it (the protocol's normalization applied), so that the
  // simulated users' w* weighs the same features the learner does.
  std::optional<learner::TrajectorySet> set;
  if (!protocol_path.empty()) {
    auto protocol = study::LoadProtocol(protocol_path);
    if (!protocol.ok()) return fail(protocol.status().message());
    if (bot_options.study.empty()) bot_options.study = protocol->study_id;
    if (features.empty()) {
      auto loaded = study::LoadTrajectories(*protocol);
      if (!loaded.ok()) return fail(protocol_path + ": " + loaded.status().message());
      set = std::move(loaded).value();
    }
  }
  if (!set && features.empty()) return fail("--protocol FILE or --features FILE is required");
  if (bot_options.study.empty()) return fail("--study ID is required");
  if (bot_options.participants < 0 || bot_options.concurrency < 1)
    return fail("--participants must be >= 0 and --concurrency >= 1");
  if (!set) {
    auto loaded = learner::LoadTrajectorySetCsv(features);
    if (!loaded.ok()) return fail(loaded.status().message());
    set = std::move(loaded).value();
  }
  const bot::BotReport report = bot::RunBots(bot_options, *set);
  std::cout << bot::FormatReport(report);
  return report.completed == bot_options.participants && report.errors.empty() ? 0 : 1;
}

}  // namespace scalestudy
