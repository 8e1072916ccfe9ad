// A real study server for tests: a shipped protocol, its trajectory set generated in-process, a
// temporary database and secret, and the HTTP server on an ephemeral loopback port.
#ifndef TESTS_SERVER_TEST_SERVER_H_
#define TESTS_SERVER_TEST_SERVER_H_

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <thread>

#include "environments/set_files.h"
#include "http/study_server.h"
#include "learner/trajectory_set.h"
#include "store/database.h"
#include "study/engine.h"
#include "study/protocol.h"
#include "test_study.h"

// clang-format off
// After the project's headers (and so Eigen): the <resolv.h> that httplib.h includes defines
// _res, a parameter name inside Eigen.
#include <httplib.h>
// clang-format on

namespace scalestudy::testing {

struct TestServerOptions {
  std::string secret = "0123456789abcdef0123456789abcdef";
  int port = 0;                       // 0: an ephemeral port
  study::AdminAuth* admin = nullptr;  // null: the admin routes answer 401
  std::function<void(const std::string&)> request_log = nullptr;  // one line per request
  std::function<void(const std::string&)> error_log = nullptr;    // the engine's failures
  // Replaces the protocol's min_answer_ms: 0 (no floor) lets the tests' hand-written requests
  // answer a query at once; nullopt keeps the protocol's.
  std::optional<int> min_answer_ms = 0;
  std::function<study::WallClock::time_point()> clock = nullptr;  // null: the system's
  int registrations_per_minute = 0;     // per address; 0: no limit (tests register many)
  int bearer_failures_per_minute = 10;  // wrong Bearer tokens per address, then 429
  bool behind_proxy = false;            // trust X-Forwarded-For and X-Forwarded-Proto
  std::optional<std::uint64_t> seed = std::nullopt;  // serve --seed: replaces the protocol's
};

// The shipped protocol `name` as JSON for a `scalestudy serve` process: its features (as
// generated, before the protocol's "normalize") written to `dir`/features.csv and its videos
// looked for in `dir` (bots need no videos).
inline nlohmann::json ProtocolServedFrom(const std::string& name, const std::string& dir) {
  const std::string source =
      std::string(SCALESTUDY_SOURCE_DIR) + "/study_protocols/" + name + ".json";
  if (!environments::WriteFeaturesCsv(RawSetFor(study::LoadProtocol(source).value()),
                                      dir + "/features.csv")
           .ok())
    throw std::runtime_error("cannot write " + dir + "/features.csv");
  nlohmann::json text = nlohmann::json::parse(std::ifstream(source));
  text["trajectories"]["features"] = dir + "/features.csv";
  text["trajectories"]["videos"] = dir;
  return text;
}

// The protocol as a TestServer serves it.
inline study::Protocol ServedProtocol(study::Protocol protocol, const TestServerOptions& options) {
  if (options.min_answer_ms) protocol.min_answer_ms = *options.min_answer_ms;
  return protocol;
}

class TestServer {
 public:
  // Serves `protocol` on the database `db_path` (created if missing).
  TestServer(const study::Protocol& protocol, const std::string& db_path,
             const std::string& videos_dir, TestServerOptions options)
      : engine_(study::StudyEngine::Create(
                    ServedProtocol(protocol, options), SetFor(protocol),
                    {db_path, options.secret, 4, 0, options.error_log, options.clock, options.seed})
                    .value()) {
    Serve(videos_dir, options);
  }
  TestServer(const study::Protocol& protocol, const std::string& db_path,
             const std::string& videos_dir,
             const std::string& secret = "0123456789abcdef0123456789abcdef", int port = 0,
             study::AdminAuth* admin = nullptr,
             std::function<void(const std::string&)> log = nullptr)
      : TestServer(protocol, db_path, videos_dir, {secret, port, admin, std::move(log)}) {}
  ~TestServer() {
    server_->Stop();
    thread_.join();
  }

  std::string url() const { return "http://127.0.0.1:" + std::to_string(port_); }
  int port() const { return port_; }
  study::StudyEngine& engine() { return *engine_; }

 private:
  void Serve(const std::string& videos_dir, const TestServerOptions& test_options) {
    http::ServerOptions options;
    options.web_dir = std::string(SCALESTUDY_SOURCE_DIR) + "/web";
    options.videos_dir = videos_dir;
    options.threads = 16;
    options.admin = test_options.admin;
    options.log = test_options.request_log;
    options.registrations_per_minute = test_options.registrations_per_minute;
    options.bearer_failures_per_minute = test_options.bearer_failures_per_minute;
    options.behind_proxy = test_options.behind_proxy;
    server_ = std::make_unique<http::StudyServer>(*engine_, options);
    port_ = server_->Bind("127.0.0.1", test_options.port).value();
    thread_ = std::thread([this] { server_->Run(); });
    // Ready when /healthz answers (the socket listens already, so this waits for Run() and not
    // for a guess of the machine's speed).
    httplib::Client client(url());
    client.set_read_timeout(120);
    if (auto r = client.Get("/healthz"); !r || r->status != 200) {
      std::fprintf(stderr, "TestServer: %s/healthz did not answer\n", url().c_str());
      std::abort();
    }
  }

  std::unique_ptr<study::StudyEngine> engine_;
  std::unique_ptr<http::StudyServer> server_;
  int port_ = 0;
  std::thread thread_;
};

// The number of rows of `table`.
inline std::int64_t CountRows(const std::string& db_path, const std::string& table) {
  auto db = store::Database::Open(db_path).value();
  auto s = db->Prepare("SELECT COUNT(*) FROM " + table).value();
  s.Step().value();
  return s.ColumnInt(0);
}

}  // namespace scalestudy::testing

#endif  // TESTS_SERVER_TEST_SERVER_H_
