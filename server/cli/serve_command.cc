#include <pthread.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <functional>
#include <iostream>
#include <mutex>
#include <optional>
#include <thread>

#include "cli/commands.h"
#include "cli/options.h"
#include "cli/progress_bar.h"
#include "cli/serve_options.h"
#include "cli/studies_folder.h"
#include "http/study_server.h"
#include "learner/trajectory_set.h"
#include "store/database.h"
#include "store/sqlite_database.h"
#include "study/admin_auth.h"
#include "study/engine.h"
#include "study/protocol.h"
#include "study/server_secret.h"
#include "study/study_files.h"

namespace scalestudy {
namespace {

std::string UtcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof(buffer), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buffer;
}

// Every connection is a file descriptor: the soft limit (often 1024) is raised towards the hard
// one, enough for `connections` plus the database and files when the hard limit allows.
void RaiseOpenFileLimit(int connections) {
  rlimit limit{};
  if (::getrlimit(RLIMIT_NOFILE, &limit) != 0) return;
  const rlim_t wanted = static_cast<rlim_t>(connections) + 256;
  const rlim_t target = limit.rlim_max == RLIM_INFINITY ? wanted : std::min(wanted, limit.rlim_max);
  if (limit.rlim_cur != RLIM_INFINITY && limit.rlim_cur < target) {
    limit.rlim_cur = target;
    ::setrlimit(RLIMIT_NOFILE, &limit);
  }
  if (limit.rlim_cur != RLIM_INFINITY && limit.rlim_cur < static_cast<rlim_t>(connections))
    std::cerr << "scalestudy serve: at most " << limit.rlim_cur
              << " open files (ulimit -n): fewer connections than --max-connections " << connections
              << " can be open\n";
}

// The database (checked writable now rather than answering every write with 503 later) and
// the server secret of its participants' links.
struct Storage {
  std::string db_path;
  std::string secret;
};

// `default_name`: the file's name in data/ when --db is not given.
base::StatusOr<Storage> OpenStorage(const ServeOptions& options, const std::string& default_name) {
  Storage storage{options.db_path, ""};
  if (store::IsPostgresTarget(storage.db_path)) {  // a server's database: nothing on this disk
    auto secret = study::LoadOrCreateSecret(options.secret_path);
    if (!secret.ok()) return secret.status();
    storage.secret = *secret;
    return storage;
  }
  if (storage.db_path.empty()) storage.db_path = "data/" + default_name + ".sqlite3";
  // A new database's folder is made, as export and analyze make their output folders.
  const std::filesystem::path folder = std::filesystem::path(storage.db_path).parent_path();
  std::error_code error;
  if (!folder.empty() && !std::filesystem::exists(folder, error)) {
    std::filesystem::create_directories(folder, error);
    if (error)
      return base::Status::Error("cannot create the folder " + folder.string() +
                                 " for the database " + storage.db_path + ": " + error.message());
    std::cerr << "scalestudy serve: created the folder " << folder.string() << "\n";
  }
  if (auto writable = store::SqliteDatabase::CheckWritable(storage.db_path); !writable.ok())
    return writable;
  struct stat file {};
  if (::stat(storage.db_path.c_str(), &file) == 0 && (file.st_mode & 077) != 0) {
    char mode[8];
    std::snprintf(mode, sizeof(mode), "%04o", static_cast<unsigned>(file.st_mode & 0777));
    std::cerr << "scalestudy serve: warning: " << storage.db_path << " (mode " << mode
              << ") can be read by other users of this machine, and it holds recruitment ids "
                 "and free text: chmod 600 "
              << storage.db_path << "*\n";
  }
  auto secret = study::LoadOrCreateSecret(options.secret_path.empty() ? storage.db_path + ".secret"
                                                                      : options.secret_path);
  if (!secret.ok()) return secret.status();
  storage.secret = *secret;
  return storage;
}

http::ServerOptions HttpOptions(const ServeOptions& options, const std::string& videos,
                                study::AdminAuth* admin,
                                std::function<void(const std::string&)> log) {
  http::ServerOptions out;
  out.web_dir = options.web_dir;
  out.videos_dir = videos;
  out.threads = options.threads;
  out.io_threads = options.io_threads;
  out.request_deadline = std::chrono::milliseconds(std::lround(options.request_deadline_s * 1000));
  out.keep_alive_timeout = std::chrono::milliseconds(std::lround(options.keep_alive_s * 1000));
  out.max_connections = options.max_connections;
  out.admin = admin;
  out.behind_proxy = options.behind_proxy;
  out.registrations_per_minute = options.registrations_per_minute;
  if (!options.quiet) out.log = std::move(log);
  return out;
}

void PrintLinks(const std::vector<std::shared_ptr<http::ServedStudy>>& studies,
                const std::string& host, int port, const std::string& public_url,
                const std::string& db_path, bool token_from_environment,
                const std::string& generated_admin_token) {
  const std::string url =
      public_url.empty() ? "http://" + host + ":" + std::to_string(port) : public_url;
  for (const auto& study : studies) {
    std::cout << "scalestudy: serving study '" << study->id() << "' on " << host << ":" << port
              << " (database " << db_path << ", " << study->missing_media
              << " media files missing)\n"
              << "  participant link:  " << url << "/s/" << study->id()
              << "   (Prolific: append ?PROLIFIC_PID={{%PROLIFIC_PID%}}&STUDY_ID={{%STUDY_ID%}}"
                 "&SESSION_ID={{%SESSION_ID%}})\n";
  }
  std::cout << "  experimenter link: " << url << "/admin"
            << (token_from_environment ? "   (admin token: SCALESTUDY_ADMIN_TOKEN)\n"
                : generated_admin_token.empty()
                    ? "   (admin token: the one printed at the first start; only its hash is "
                      "kept)\n"
                    : "\n  admin token (shown this once, only its hash is kept): " +
                          generated_admin_token + "\n")
            << "Stop with Ctrl-C.\n"
            << std::flush;
}

// Serves until SIGINT or SIGTERM, which the caller has blocked in every thread with SIGHUP: one
// waiting thread takes them, rereads the studies on SIGHUP and stops the server on the others;
// Run() returns once in-flight requests are done.
void ServeUntilStopped(http::StudyServer& server, const sigset_t& signals,
                       const std::function<void()>& reread) {
  std::thread stopper([&] {
    for (;;) {
      int signal = 0;
      sigwait(&signals, &signal);
      if (signal == SIGHUP) {
        reread();
        continue;
      }
      std::cerr << "scalestudy: " << (signal == SIGINT ? "SIGINT" : "SIGTERM") << ", stopping\n";
      server.Stop();
      return;
    }
  });
  server.Run();
  // Run() also returns if the listening socket fails: wake the stopper so it can be joined.
  pthread_kill(stopper.native_handle(), SIGTERM);
  stopper.join();
}

// What a reread changed, in one line for the log.
std::string RereadSummary(const nlohmann::json& report) {
  std::string line = "studies reread:";
  for (const char* key : {"added", "reloaded", "closed", "unchanged"}) {
    line += std::string(" ") + key + " [";
    for (size_t i = 0; i < report[key].size(); ++i)
      line += (i ? ", " : "") + report[key][i].get<std::string>();
    line += "]";
  }
  for (const auto& refused : report["refused"])
    line += "; refused " + refused["file"].get<std::string>() + ": " +
            refused["reason"].get<std::string>();
  return line;
}

// The database's default name: the study's (one protocol) or "studies" (a folder).
base::StatusOr<std::string> DefaultDatabaseName(const ServeOptions& options) {
  if (options.protocol_path.empty()) return std::string("studies");
  auto protocol = study::LoadProtocol(options.protocol_path);
  if (!protocol.ok()) return protocol.status();
  return protocol->study_id;
}

// The study of --protocol, or the studies of --studies: those of the lab's other studies that
// load are served; each refused file is said, and a reread (SIGHUP) tries it again once fixed.
base::Status LoadServedStudies(const ServeOptions& options, StudiesFolder& studies) {
  if (!options.protocol_path.empty()) return studies.LoadFile(options.protocol_path);
  auto loaded = studies.LoadFolder(options.studies_dir);
  if (!loaded.ok()) return loaded.status();
  for (const auto& refused : (*loaded)["refused"])
    std::cerr << "scalestudy serve: warning: not serving " << refused["file"].get<std::string>()
              << ": " << refused["reason"].get<std::string>() << "\n";
  return base::Status::Ok();
}

// SIGHUP: the studies folder reread (`reread`), and the reread audited; with one protocol file
// there is nothing to reread.
void RereadOnSighup(const ServeOptions& options,
                    const std::function<base::StatusOr<nlohmann::json>()>& reread,
                    study::AdminAuth& admin, const std::function<void(const std::string&)>& log) {
  if (options.studies_dir.empty()) {
    log("SIGHUP: nothing to reread (one protocol file, --protocol; restart to change it)");
    return;
  }
  auto report = reread();
  if (!report.ok()) return log("SIGHUP: " + report.status().message());
  if (base::Status s = admin.Audit("SIGHUP", "reread_studies", std::nullopt, report->dump(), "");
      !s.ok())
    log("storage error (audit log, SIGHUP reread): " + s.message());
}

int RunServe(const ServeOptions& options) {
  auto default_name = DefaultDatabaseName(options);
  if (!default_name.ok()) return CommandError("serve", default_name.status().message());
  auto storage = OpenStorage(options, *default_name);
  if (!storage.ok()) return CommandError("serve", storage.status().message());
  if (!std::filesystem::is_regular_file(options.web_dir + "/participant.html"))
    return CommandError("serve", "--web " + options.web_dir + ": participant.html not found there");

  // Failures (what a 503 or 500 does not tell the client) are logged even with --quiet.
  std::mutex log_mutex;
  std::function<void(const std::string&)> log = [&log_mutex](const std::string& line) {
    std::lock_guard lock(log_mutex);
    std::cerr << UtcNow() << " " << line << "\n";
  };
  StudiesFolder studies({.database = storage->db_path,
                         .secret_key = storage->secret,
                         .allow_missing_videos = options.allow_missing_videos,
                         .seed = options.seed,
                         .log = log,
                         .warning =
                             [](const std::string& warning) {
                               std::cerr << "scalestudy serve: warning: " << warning << "\n";
                             },
                         .media_progress = ProgressBar("scalestudy serve: inspecting videos")});
  if (base::Status loaded = LoadServedStudies(options, studies); !loaded.ok())
    return CommandError("serve", loaded.message());

  // The experimenters' token: SCALESTUDY_ADMIN_TOKEN, or generated now (printed below, once).
  std::string generated_admin_token;
  std::optional<std::string> environment_token;
  if (const char* value = std::getenv("SCALESTUDY_ADMIN_TOKEN"); value != nullptr && *value)
    environment_token = value;
  auto admin = study::AdminAuth::Open(storage->db_path, environment_token, &generated_admin_token);
  if (!admin.ok()) return CommandError("serve", admin.status().message());

  RaiseOpenFileLimit(options.max_connections);
  http::ServerOptions server_options = HttpOptions(options, "", admin->get(), log);
  server_options.failure_log = log;
  std::function<base::StatusOr<nlohmann::json>()> reread = [&studies, log] {
    auto report = studies.Reread();
    if (report.ok()) log(RereadSummary(*report));
    return report;
  };
  if (!options.studies_dir.empty()) server_options.reload = reread;
  http::StudyServer server(studies.catalog(), std::move(server_options));
  // Blocked before the server's threads exist, so that only the stopper takes them.
  sigset_t signals;
  sigemptyset(&signals);
  for (int signal : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&signals, signal);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  auto bound = server.Bind(options.host, options.port);
  if (!bound.ok()) return CommandError("serve", bound.status().message());
  PrintLinks(studies.catalog().All(), options.host, *bound, options.public_url, storage->db_path,
             environment_token.has_value(), generated_admin_token);
  ServeUntilStopped(server, signals, [&] { RereadOnSighup(options, reread, **admin, log); });
  std::cerr << "scalestudy: stopped\n";
  return 0;
}

}  // namespace

int ServeCommand(const std::vector<std::string>& args) {
  ServeOptions options;
  if (auto exit_code = ReadServeOptions(args, options)) return *exit_code;
  return RunServe(options);
}

}  // namespace scalestudy
