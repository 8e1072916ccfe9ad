#include "cli/serve_options.h"

#include <charconv>
#include <iostream>

#include "cli/options.h"
#include "store/database.h"
#include "study/protocol.h"

namespace scalestudy {
namespace {

// A seed as the protocol's "seed" takes it: a decimal integer in [0, study::kMaxStudySeed].
std::optional<std::uint64_t> ParseSeed(const std::string& text) {
  std::uint64_t value = 0;
  const char* end = text.data() + text.size();
  const auto [stop, error] = std::from_chars(text.data(), end, value);
  if (text.empty() || error != std::errc() || stop != end || value > study::kMaxStudySeed)
    return std::nullopt;
  return value;
}

}  // namespace

base::Status ServeOptions::Validate() const {
  auto invalid = [](const char* option, const std::string& what) {
    return base::Status::InvalidArgument(option, std::string(option) + ": " + what);
  };
  if (protocol_path.empty() && studies_dir.empty())
    return invalid("--protocol",
                   "a protocol FILE is required (or --studies DIR for every protocol in DIR)");
  if (!protocol_path.empty() && !studies_dir.empty())
    return invalid("--studies", "give either --protocol FILE or --studies DIR, not both");
  if (store::IsPostgresTarget(db_path) && secret_path.empty())
    return invalid("--secret-file",
                   "required with a PostgreSQL --db: every server of the database must make the "
                   "same participant links, so give them all the same secret file (created by the "
                   "first server that finds none)");
  if (port < 0 || port > 65535) return invalid("--port", "must be in [0, 65535]");
  if (threads < 1) return invalid("--threads", "must be at least 1");
  if (io_threads < 0) return invalid("--io-threads", "must be at least 0 (0: one per core)");
  if (!(request_deadline_s > 0 && request_deadline_s <= 3600))
    return invalid("--request-deadline", "must be in (0, 3600] seconds");
  if (!(keep_alive_s > 0 && keep_alive_s <= 3600))
    return invalid("--keep-alive-timeout", "must be in (0, 3600] seconds");
  if (max_connections < 1) return invalid("--max-connections", "must be at least 1");
  if (registrations_per_minute < 0)
    return invalid("--registrations-per-minute", "must be at least 0 (0: no limit)");
  if (seed && *seed > study::kMaxStudySeed)
    return invalid("--seed",
                   "expected an integer in [0, " + std::to_string(study::kMaxStudySeed) + "]");
  return base::Status::Ok();
}

namespace {

// The options of `scalestudy serve`, read into `out` (and --seed's text into `seed_text`).
boost::program_options::options_description ServeOptionsDescription(ServeOptions& out,
                                                                    std::string& seed_text) {
  namespace po = boost::program_options;
  const ServeOptions defaults;
  po::options_description options("scalestudy serve: run a study (pages, JSON API, videos)");
  options.add_options()("help,h", "show this help")("protocol", po::value(&out.protocol_path),
                                                    "the study protocol (study_protocols/*.json)")(
      "studies", po::value(&out.studies_dir),
      "serve every protocol (*.json) in this folder, each under its own study id, on one "
      "database; SIGHUP rereads it (new files are added, changed ones reloaded, removed ones "
      "closed)")(
      "db", po::value(&out.db_path),
      "the study database: an SQLite file (default: data/<study id>.sqlite3, with --studies "
      "data/studies.sqlite3), or a PostgreSQL "
      "connection URI postgresql://USER@HOST:PORT/DB, which any number of servers may share (the "
      "password from PGPASSWORD or ~/.pgpass)")(
      "host", po::value(&out.host)->default_value(defaults.host), "address to listen on")(
      "port", po::value(&out.port)->default_value(defaults.port),
      "port (0: any free port, printed)")("web",
                                          po::value(&out.web_dir)->default_value(defaults.web_dir),
                                          "folder of the participant pages")(
      "secret-file", po::value(&out.secret_path),
      "the server secret for participant links (default: <db>.secret for an SQLite file; "
      "required with PostgreSQL, the same file for every server; created if missing)")(
      "public-url", po::value(&out.public_url),
      "the address participants use, for the printed links (default: http://host:port)")(
      "threads", po::value(&out.threads)->default_value(defaults.threads),
      "worker threads for the requests that use the database or the learner")(
      "io-threads", po::value(&out.io_threads)->default_value(defaults.io_threads),
      "threads of the event loop that holds every connection (0: one per core)")(
      "request-deadline",
      po::value(&out.request_deadline_s)->default_value(defaults.request_deadline_s),
      "seconds within which a request's headers and body must arrive, from its first byte")(
      "keep-alive-timeout", po::value(&out.keep_alive_s)->default_value(defaults.keep_alive_s),
      "seconds a connection may wait idle for its next request")(
      "max-connections", po::value(&out.max_connections)->default_value(defaults.max_connections),
      "open connections at most; beyond them a new one gets 503 (logged once a minute)")(
      "allow-missing-videos", "start even if videos or posters are missing (bot dry runs)")(
      "behind-proxy",
      "a reverse proxy forwards the requests: take the client's address from X-Forwarded-For "
      "and the scheme from X-Forwarded-Proto")(
      "registrations-per-minute",
      po::value(&out.registrations_per_minute)->default_value(defaults.registrations_per_minute),
      "new participants one address may register per minute, then 429 (0: no limit; raise it "
      "for a lab where many participants share one address)")(
      "seed", po::value(&seed_text),
      "the study's seed, replacing the protocol's: each participant's queries follow from it and "
      "their position in registration order, so the same answers give the same queries again "
      "(default: the protocol's seed, else random)")("quiet", "no request log");
  return options;
}

}  // namespace

std::optional<int> ReadServeOptions(const std::vector<std::string>& args, ServeOptions& out) {
  std::string seed_text;
  const auto options = ServeOptionsDescription(out, seed_text);
  boost::program_options::variables_map vm;
  if (auto exit_code = ParseOptions(args, options, vm, "scalestudy serve")) return exit_code;
  out.allow_missing_videos = vm.count("allow-missing-videos") > 0;
  out.behind_proxy = vm.count("behind-proxy") > 0;
  out.quiet = vm.count("quiet") > 0;
  if (vm.count("seed")) {
    out.seed = ParseSeed(seed_text);
    if (!out.seed) {
      std::cerr << "scalestudy serve: --seed '" << seed_text << "': expected an integer in [0, "
                << study::kMaxStudySeed << "]\n";
      return 2;
    }
  }
  if (base::Status s = out.Validate(); !s.ok()) {
    std::cerr << "scalestudy serve: " << s.message() << "\n";
    return 2;
  }
  return std::nullopt;
}

}  // namespace scalestudy
