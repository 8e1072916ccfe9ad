#include <pthread.h>
#include <signal.h>
#include <sys/resource.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <optional>
#include <thread>

#include "cli/commands.h"
#include "cli/options.h"
#include "http/study_server.h"
#include "learner/trajectory_set.h"
#include "store/database.h"
#include "study/admin_auth.h"
#include "study/engine.h"
#include "study/protocol.h"
#include "study/server_secret.h"

#ifndef SCALESTUDY_WEB_DIR
#define SCALESTUDY_WEB_DIR "web"
#endif

namespace scalestudy {
namespace {

// The first few trajectories whose video or poster is missing.
std::vector<std::string> MissingMedia(const learner::TrajectorySet& set, const std::string& dir) {
  std::vector<std::string> missing;
  for (const std::string& id : set.ids()) {
    for (const char* extension : {".mp4", ".jpg"}) {
      if (!std::filesystem::is_regular_file(dir + "/" + id + extension))
        missing.push_back(dir + "/" + id + extension);
    }
  }
  return missing;
}

std::string UtcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof(buffer), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buffer;
}

// A seed as the protocol's "seed" takes it: a decimal integer in [0, study::kMaxStudySeed].
std::optional<std::uint64_t> ParseSeed(const std::string& text) {
  std::uint64_t value = 0;
  const char* end = text.data() + text.size();
  const auto [stop, error] = std::from_chars(text.data(), end, value);
  if (text.empty() || error != std::errc() || stop != end || value > study::kMaxStudySeed)
    return std::nullopt;
  return value;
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

}  // namespace

int ServeCommand(const std::vector<std::string>& args) {
  namespace po = boost::program_options;
  std::string protocol_path, db_path, host = "127.0.0.1", web_dir = SCALESTUDY_WEB_DIR, secret_path,
                                      public_url, seed_text;
  int port = 8080, threads = 16, io_threads = 0, registrations_per_minute = 20,
      max_connections = 20'000;
  double request_deadline_s = 10, keep_alive_s = 5;
  po::options_description options("scalestudy serve: run a study (pages, JSON API, videos)");
  options.add_options()("help,h", "show this help")("protocol", po::value(&protocol_path),
                                                    "the study protocol (study_protocols/*.json)")(
      "db", po::value(&db_path), "SQLite database (default: data/<study id>.sqlite3)")(
      "host", po::value(&host)->default_value(host), "address to listen on")(
      "port", po::value(&port)->default_value(port), "port (0: any free port, printed)")(
      "web", po::value(&web_dir)->default_value(web_dir), "folder of the participant pages")(
      "secret-file", po::value(&secret_path),
      "the server secret for participant links (default: <db>.secret; created if missing)")(
      "public-url", po::value(&public_url),
      "the address participants use, for the printed links (default: http://host:port)")(
      "threads", po::value(&threads)->default_value(threads),
      "worker threads for the requests that use the database or the learner")(
      "io-threads", po::value(&io_threads)->default_value(io_threads),
      "threads of the event loop that holds every connection (0: one per core)")(
      "request-deadline", po::value(&request_deadline_s)->default_value(request_deadline_s),
      "seconds within which a request's headers and body must arrive, from its first byte")(
      "keep-alive-timeout", po::value(&keep_alive_s)->default_value(keep_alive_s),
      "seconds a connection may wait idle for its next request")(
      "max-connections", po::value(&max_connections)->default_value(max_connections),
      "open connections at most; beyond them a new one gets 503 (logged once a minute)")(
      "allow-missing-videos", "start even if videos or posters are missing (bot dry runs)")(
      "behind-proxy",
      "a reverse proxy forwards the requests: take the client's address from X-Forwarded-For "
      "and the scheme from X-Forwarded-Proto")(
      "registrations-per-minute", po::value(&registrations_per_minute)->default_value(20),
      "new participants one address may register per minute, then 429 (0: no limit; raise it "
      "for a lab where many participants share one address)")(
      "seed", po::value(&seed_text),
      "the study's seed, replacing the protocol's: each participant's queries follow from it and "
      "their position in registration order, so the same answers give the same queries again "
      "(default: the protocol's seed, else random)")("quiet", "no request log");
  po::variables_map vm;
  if (auto exit_code = ParseOptions(args, options, vm, "scalestudy serve")) return *exit_code;
  auto fail = [](const std::string& message) {
    std::cerr << "scalestudy serve: " << message << "\n";
    return 1;
  };
  if (protocol_path.empty()) {
    std::cerr << "scalestudy serve: --protocol FILE is required\n";
    return 2;
  }
  if (threads < 1 || io_threads < 0 || max_connections < 1 || !(request_deadline_s > 0) ||
      !(keep_alive_s > 0) || request_deadline_s > 3600 || keep_alive_s > 3600) {
    std::cerr << "scalestudy serve: --threads and --max-connections must be >= 1, --io-threads "
                 ">= 0, --request-deadline and --keep-alive-timeout in (0, 3600] seconds\n";
    return 2;
  }
  if (registrations_per_minute < 0) {
    std::cerr << "scalestudy serve: --registrations-per-minute must be >= 0 (0: no limit)\n";
    return 2;
  }
  std::optional<std::uint64_t> seed;
  if (vm.count("seed")) {
    seed = ParseSeed(seed_text);
    if (!seed) {
      std::cerr << "scalestudy serve: --seed '" << seed_text << "': expected an integer in [0, "
                << study::kMaxStudySeed << "]\n";
      return 2;
    }
  }
  auto protocol = study::LoadProtocol(protocol_path);
  if (!protocol.ok()) return fail(protocol.status().message());
  const std::string features = protocol->trajectories.features;
  if (!std::filesystem::exists(features)) {
    std::string hint = "make the trajectory set first";
    if (!protocol->trajectories.generate_environment.empty()) {
      hint =
          "make it with: scalestudy envs generate " + protocol->trajectories.generate_environment +
          " --n " + std::to_string(protocol->trajectories.generate_size) + " --seed " +
          std::to_string(protocol->trajectories.generate_seed) + " --out " +
          std::filesystem::path(features).parent_path().string() + " && scalestudy render --set " +
          std::filesystem::path(features).parent_path().string();
    }
    return fail(protocol_path + ": trajectories.features '" + features + "' does not exist; " +
                hint);
  }
  auto set = learner::LoadTrajectorySetCsv(features);
  if (!set.ok()) return fail(set.status().message());
  const std::string videos = protocol->trajectories.videos;
  const auto missing = MissingMedia(*set, videos);
  if (!missing.empty() && !vm.count("allow-missing-videos")) {
    return fail(std::to_string(missing.size()) + " videos or posters are missing, e.g. " +
                missing.front() + "; render them (scalestudy render --set DIR) or pass " +
                "--allow-missing-videos for a dry run with bots");
  }
  if (db_path.empty()) {
    std::filesystem::create_directories("data");
    db_path = "data/" + protocol->study_id + ".sqlite3";
  }
  // Refused now rather than answering every write with 503 later.
  if (auto writable = store::Database::CheckWritable(db_path); !writable.ok())
    return fail(writable.message());
  if (secret_path.empty()) secret_path = db_path + ".secret";
  auto secret = study::LoadOrCreateSecret(secret_path);
  if (!secret.ok()) return fail(secret.status().message());
  if (!std::filesystem::is_regular_file(web_dir + "/participant.html"))
    return fail("--web " + web_dir + ": participant.html not found there");

  const std::string study_id = protocol->study_id;
  // Failures (what a 503 or 500 does not tell the client) are logged even with --quiet.
  std::mutex log_mutex;
  study::EngineOptions engine_options{db_path, *secret, 8};
  engine_options.seed = seed;
  engine_options.log = [&log_mutex](const std::string& line) {
    std::lock_guard lock(log_mutex);
    std::cerr << UtcNow() << " " << line << "\n";
  };
  auto engine = study::StudyEngine::Create(std::move(protocol).value(), std::move(set).value(),
                                           engine_options);
  if (!engine.ok()) return fail(db_path + ": " + engine.status().message());

  // The experimenters' token: SCALESTUDY_ADMIN_TOKEN, or generated now (printed below, once).
  std::string generated_admin_token;
  std::optional<std::string> environment_token;
  if (const char* value = std::getenv("SCALESTUDY_ADMIN_TOKEN"); value != nullptr && *value)
    environment_token = value;
  auto admin = study::AdminAuth::Open(db_path, environment_token, &generated_admin_token);
  if (!admin.ok()) return fail(admin.status().message());

  http::ServerOptions server_options;
  server_options.web_dir = web_dir;
  server_options.videos_dir = videos;
  server_options.threads = threads;
  server_options.io_threads = io_threads;
  server_options.request_deadline =
      std::chrono::milliseconds(std::lround(request_deadline_s * 1000));
  server_options.keep_alive_timeout = std::chrono::milliseconds(std::lround(keep_alive_s * 1000));
  server_options.max_connections = max_connections;
  RaiseOpenFileLimit(max_connections);
  server_options.admin = admin->get();
  server_options.behind_proxy = vm.count("behind-proxy") > 0;
  server_options.registrations_per_minute = registrations_per_minute;
  if (!vm.count("quiet")) {
    server_options.log = [&log_mutex](const std::string& line) {
      std::lock_guard lock(log_mutex);
      std::cerr << UtcNow() << " " << line << "\n";
    };
  }
  http::StudyServer server(**engine, server_options);

  // SIGINT / SIGTERM: blocked in every thread, taken by one waiting thread that stops the
  // server; Run() returns once in-flight requests are done, and the database closes cleanly.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  auto bound = server.Bind(host, port);
  if (!bound.ok()) return fail(bound.status().message());
  if (public_url.empty()) public_url = "http://" + host + ":" + std::to_string(*bound);
  std::cout
      << "scalestudy: serving study '" << study_id << "' on " << host << ":" << *bound
      << " (database " << db_path << ", " << missing.size() << " media files missing)\n"
      << "  participant link:  " << public_url << "/s/" << study_id
      << "   (Prolific: append ?PROLIFIC_PID={{%PROLIFIC_PID%}}&STUDY_ID={{%STUDY_ID%}}"
         "&SESSION_ID={{%SESSION_ID%}})\n"
      << "  experimenter link: " << public_url << "/admin"
      << (environment_token ? "   (admin token: SCALESTUDY_ADMIN_TOKEN)\n"
          : generated_admin_token.empty()
              ? "   (admin token: the one printed at the first start; only its hash is kept)\n"
              : "\n  admin token (shown this once, only its hash is kept): " +
                    generated_admin_token + "\n")
      << "Stop with Ctrl-C.\n"
      << std::flush;

  std::thread stopper([&] {
    int signal = 0;
    sigwait(&stop_signals, &signal);
    std::cerr << "scalestudy: " << (signal == SIGINT ? "SIGINT" : "SIGTERM") << ", stopping\n";
    server.Stop();
  });
  server.Run();
  // Run() also returns if the listening socket fails: wake the stopper so it can be joined.
  pthread_kill(stopper.native_handle(), SIGTERM);
  stopper.join();
  std::cerr << "scalestudy: stopped\n";
  return 0;
}

}  // namespace scalestudy
