#include <iostream>

#include "cli/commands.h"
#include "study/protocol.h"

namespace scalestudy {

int CheckProtocolCommand(const std::vector<std::string>& args) {
  if (args.empty() || args[0] == "--help" || args[0] == "-h") {
    std::cout << "usage: scalestudy check-protocol FILE...\n"
                 "Validates study protocol files; an error names the file, the JSON path and what "
                 "to do.\n";
    return args.empty() ? 2 : 0;
  }
  int failures = 0;
  for (const auto& path : args) {
    auto protocol = study::LoadProtocol(path);
    if (!protocol.ok()) {
      std::cerr << protocol.status().message() << "\n";
      ++failures;
      continue;
    }
    // Queries are counted per participant: with conditions, those of the condition's blocks.
    auto queries_of = [&](const std::vector<int>& blocks) {
      int queries = 0;
      for (int b : blocks) queries += protocol->blocks[static_cast<size_t>(b)].queries;
      return queries;
    };
    std::vector<int> every_block(protocol->blocks.size());
    for (size_t b = 0; b < every_block.size(); ++b) every_block[b] = static_cast<int>(b);
    std::cout << path << ": ok: study '" << protocol->study_id << "', " << protocol->blocks.size()
              << " blocks, ";
    if (protocol->conditions.empty())
      std::cout << queries_of(every_block) << " queries per participant, ";
    std::cout << protocol->quiz.size() << " quiz questions";
    if (!protocol->conditions.empty()) {
      std::cout << ", " << protocol->conditions.size() << " between-subject conditions (";
      for (size_t c = 0; c < protocol->conditions.size(); ++c) {
        const study::Condition& condition = protocol->conditions[c];
        std::cout << (c ? "; " : "") << condition.id << ":";
        for (int b : condition.blocks)
          std::cout << " " << protocol->blocks[static_cast<size_t>(b)].id;
        std::cout << ", " << queries_of(condition.blocks) << " queries per participant";
      }
      std::cout << ")";
    }
    if (protocol->model.learned_sigma)
      std::cout << ", sigma learned in [" << protocol->model.learned_sigma->min << ", "
                << protocol->model.learned_sigma->max << "]";
    std::cout << "\n";
  }
  return failures == 0 ? 0 : 1;
}

}  // namespace scalestudy
