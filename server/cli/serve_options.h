// What `scalestudy serve` runs, read from its command line (serve_options.cc) and checked before
// anything starts (Validate). The defaults are the command's.
#ifndef SERVER_CLI_SERVE_OPTIONS_H_
#define SERVER_CLI_SERVE_OPTIONS_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "base/status.h"

#ifndef SCALESTUDY_WEB_DIR
#define SCALESTUDY_WEB_DIR "web"
#endif

namespace scalestudy {

struct ServeOptions {
  std::string protocol_path;       // --protocol: one study (or --studies)
  std::string studies_dir;         // --studies: every *.json protocol in the folder
  std::string db_path;             // --db: a file or a URI; "": data/<study id>.sqlite3 (--studies:
                                   // data/studies.sqlite3)
  std::string host = "127.0.0.1";  // --host: the address to listen on
  int port = 8080;                 // --port; 0: any free port (printed)
  std::string web_dir = SCALESTUDY_WEB_DIR;  // --web: the participant pages
  std::string secret_path;                   // --secret-file; "": <db>.secret (SQLite only)
  std::string public_url;                    // --public-url; "": http://host:port
  int threads = 16;                   // --threads: workers for the database and the learner, >= 1
  int io_threads = 0;                 // --io-threads: the event loop's threads; 0: one per core
  double request_deadline_s = 10;     // --request-deadline, in (0, 3600]
  double keep_alive_s = 5;            // --keep-alive-timeout, in (0, 3600]
  int max_connections = 20'000;       // --max-connections, >= 1
  bool allow_missing_videos = false;  // --allow-missing-videos (bot dry runs)
  bool behind_proxy = false;          // --behind-proxy: X-Forwarded-For / -Proto are trusted
  int registrations_per_minute = 20;  // per address, >= 0; 0: no limit
  std::optional<std::uint64_t> seed;  // --seed, in [0, 2^53 - 1]; replaces the protocol's
  bool quiet = false;                 // --quiet: no request log

  // kInvalidArgument naming the option ("--threads") and its range, or OK.
  base::Status Validate() const;
};

// Reads `args` into `out`. Returns an exit code when the command should stop now: 0 after
// --help, 2 after a usage error (printed, naming the option).
std::optional<int> ReadServeOptions(const std::vector<std::string>& args, ServeOptions& out);

}  // namespace scalestudy

#endif  // SERVER_CLI_SERVE_OPTIONS_H_
