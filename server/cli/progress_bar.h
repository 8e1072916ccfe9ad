// Progress of a long step on standard error, so that no command sits silent: a bar rewritten in
// place on a terminal ("inspecting videos [=====     ] 12/40"), a line per tenth otherwise (logs).
#ifndef SERVER_CLI_PROGRESS_BAR_H_
#define SERVER_CLI_PROGRESS_BAR_H_

#include <unistd.h>

#include <cstdio>
#include <functional>
#include <string>

namespace scalestudy {

inline std::function<void(int done, int total)> ProgressBar(const std::string& what) {
  const bool terminal = isatty(STDERR_FILENO) != 0;
  return [what, terminal, last_tenth = -1](int done, int total) mutable {
    if (terminal) {
      const int width = 30, filled = total > 0 ? done * width / total : width;
      std::fprintf(stderr, "\r%s [%s%s] %d/%d", what.c_str(), std::string(filled, '=').c_str(),
                   std::string(width - filled, ' ').c_str(), done, total);
      if (done == total) std::fprintf(stderr, "\n");
    } else if (const int tenth = total > 0 ? done * 10 / total : 10; tenth != last_tenth) {
      last_tenth = tenth;
      std::fprintf(stderr, "%s: %d/%d\n", what.c_str(), done, total);
    }
  };
}

}  // namespace scalestudy

#endif  // SERVER_CLI_PROGRESS_BAR_H_
