// Running a helper program (ffprobe, ffmpeg) without a shell: the arguments are passed as they
// are, so a clip's file name with spaces or quotes is one argument, never a command.
#ifndef SERVER_MEDIA_SUBPROCESS_H_
#define SERVER_MEDIA_SUBPROCESS_H_

#include <string>
#include <vector>

#include "base/status.h"

namespace scalestudy::media {

struct ProgramOutput {
  int exit_code = 0;  // 128 + the signal when a signal ended it
  std::string out, err;
};

// Runs `argv` (argv[0] looked up in PATH) to its end with its standard input closed, and
// collects what it wrote. An error only when it could not be started (its message names it).
base::StatusOr<ProgramOutput> RunProgram(const std::vector<std::string>& argv);

}  // namespace scalestudy::media

#endif  // SERVER_MEDIA_SUBPROCESS_H_
