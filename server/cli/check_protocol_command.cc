#include <iostream>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/progress_bar.h"
#include "study/protocol.h"
#include "study/study_files.h"

namespace scalestudy {

namespace {

constexpr char kUsage[] =
    "usage: scalestudy check-protocol [--allow-missing-videos | --protocol-only] FILE...\n"
    "Validates study protocol files and the files they name, with every check `serve` makes\n"
    "before it serves (the trajectory set, the trajectory ids the protocol names, the videos and\n"
    "posters): \"ok\" means `serve` will start. An error names the file, the JSON path and what\n"
    "to do; warnings (texts saying left or right, features in very different units) do not fail.\n"
    "  --allow-missing-videos  missing videos or posters are counted, not an error (as serve's)\n"
    "  --protocol-only         only the protocol file itself: not the set or media it names\n";

// The protocol at `path`, with its files unless `protocol_only`; warnings printed.
base::StatusOr<study::Protocol> Check(const std::string& path, bool protocol_only,
                                      bool allow_missing_media, size_t& missing_media) {
  missing_media = 0;
  if (protocol_only) {
    auto protocol = study::LoadProtocol(path);
    if (protocol.ok())
      for (const std::string& warning : protocol->warnings)
        std::cerr << "warning: " << warning << "\n";
    return protocol;
  }
  auto files = study::LoadStudyFiles(path, {.require_media = !allow_missing_media,
                                            .media_progress = ProgressBar("inspecting videos")});
  if (!files.ok()) return files.status();
  for (const std::string& warning : files->warnings) std::cerr << "warning: " << warning << "\n";
  missing_media = files->missing_media.size();
  return std::move(files->protocol);
}

// The queries one participant answers in `blocks` (indices into the protocol's blocks).
int QueriesOf(const study::Protocol& protocol, const std::vector<int>& blocks) {
  int queries = 0;
  for (int b : blocks) queries += protocol.blocks[static_cast<size_t>(b)].queries;
  return queries;
}

// The "ok" line of a checked protocol: its blocks, queries per participant (with conditions,
// those of each condition's blocks), quiz, conditions, sigma and normalization.
void PrintSummary(const std::string& path, const study::Protocol& protocol, bool protocol_only,
                  size_t missing_media) {
  std::vector<int> every_block(protocol.blocks.size());
  for (size_t b = 0; b < every_block.size(); ++b) every_block[b] = static_cast<int>(b);
  std::cout << path << ": ok: study '" << protocol.study_id << "', " << protocol.blocks.size()
            << " blocks, ";
  if (protocol.conditions.empty())
    std::cout << QueriesOf(protocol, every_block) << " queries per participant, ";
  std::cout << protocol.quiz.size()
            << (protocol.quiz.size() == 1 ? " quiz question" : " quiz questions");
  if (!protocol.conditions.empty()) {
    std::cout << ", " << protocol.conditions.size() << " between-subject conditions (";
    for (size_t c = 0; c < protocol.conditions.size(); ++c) {
      const study::Condition& condition = protocol.conditions[c];
      std::cout << (c ? "; " : "") << condition.id << ":";
      for (int b : condition.blocks) std::cout << " " << protocol.blocks[static_cast<size_t>(b)].id;
      std::cout << ", " << QueriesOf(protocol, condition.blocks) << " queries per participant";
    }
    std::cout << ")";
  }
  if (protocol.model.learned_sigma)
    std::cout << ", sigma learned in [" << protocol.model.learned_sigma->min << ", "
              << protocol.model.learned_sigma->max << "]";
  if (protocol.trajectories.normalize != learner::FeatureScaling::kNone)
    std::cout << ", features normalized (" << learner::ToString(protocol.trajectories.normalize)
              << ")";
  if (protocol_only) std::cout << " (the protocol only: its set and media were not checked)";
  if (missing_media > 0) std::cout << ", " << missing_media << " media files missing";
  std::cout << "\n";
}

}  // namespace

int CheckProtocolCommand(const std::vector<std::string>& args) {
  bool protocol_only = false, allow_missing_media = false;
  std::vector<std::string> paths;
  for (const std::string& arg : args) {
    if (arg == "--help" || arg == "-h") {
      std::cout << kUsage;
      return 0;
    }
    if (arg == "--protocol-only") {
      protocol_only = true;
    } else if (arg == "--allow-missing-videos") {
      allow_missing_media = true;
    } else if (arg.starts_with("--")) {
      std::cerr << "scalestudy check-protocol: unknown option " << arg << "\n" << kUsage;
      return 2;
    } else {
      paths.push_back(arg);
    }
  }
  if (paths.empty()) {
    std::cerr << kUsage;
    return 2;
  }
  int failures = 0;
  for (const auto& path : paths) {
    size_t missing_media = 0;
    auto protocol = Check(path, protocol_only, allow_missing_media, missing_media);
    if (!protocol.ok()) {
      std::cerr << protocol.status().message() << "\n";
      ++failures;
      continue;
    }
    PrintSummary(path, *protocol, protocol_only, missing_media);
  }
  return failures == 0 ? 0 : 1;
}

}  // namespace scalestudy
