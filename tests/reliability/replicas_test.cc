// Replicas: several `scalestudy serve` processes on one PostgreSQL database, as
// docker/compose.scale.yaml runs them, behind the shipped docker/nginx.conf (its upstreams
// pointed at this test's loopback ports). Registrations through both get distinct, gap-free
// slots; a participant bounced between replicas on every request is shown exactly the queries a
// single server shows; replicas SIGKILLed mid-study and PostgreSQL restarted mid-study lose no
// acknowledged answer and store none twice.
//
// Needs the PostgreSQL server for tests (SCALESTUDY_TEST_POSTGRES, test_databases.h) and nginx;
// the restart test also the command that restarts that server
// (SCALESTUDY_TEST_POSTGRES_RESTART, set by scripts/test).
#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <map>
#include <random>
#include <set>

#include "../server/test_databases.h"
#include "../server/test_server.h"
#include "bot/study_bot.h"
#include "server_process.h"
#include "stored_as_acknowledged.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

// `text` with every `from` replaced by `to`.
std::string ReplaceAll(std::string text, const std::string& from, const std::string& to) {
  for (size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
    text.replace(at, from.size(), to);
  return text;
}

// nginx with the shipped configuration, its replicas and folders this test's.
class NginxProcess {
 public:
  NginxProcess(const std::string& dir, int port, const std::vector<int>& replicas)
      : dir_(dir), port_(port) {
    std::stringstream shipped;
    shipped << std::ifstream(std::string(SCALESTUDY_SOURCE_DIR) + "/docker/nginx.conf").rdbuf();
    std::string conf = ReplaceAll(shipped.str(), "/tmp/scalestudy_nginx", dir_ + "/nginx");
    conf = ReplaceAll(conf, "replica1:8080", "127.0.0.1:" + std::to_string(replicas.at(0)));
    conf = ReplaceAll(conf, "replica2:8080", "127.0.0.1:" + std::to_string(replicas.at(1)));
    conf = ReplaceAll(conf, "listen 8080;", "listen 127.0.0.1:" + std::to_string(port) + ";");
    conf = ReplaceAll(conf, "/srv/media/", dir_ + "/media/");
    std::filesystem::create_directories(dir_ + "/nginx");
    std::ofstream(dir_ + "/nginx.conf") << conf;
  }
  ~NginxProcess() { Stop(); }

  // Whether nginx accepts the configuration (nginx -t).
  bool Test() {
    return std::system(("nginx -q -t -p " + dir_ + "/nginx -c " + dir_ + "/nginx.conf 2>" + dir_ +
                        "/nginx_test.log")
                           .c_str()) == 0;
  }
  bool Start() {
    pid_ = ::fork();
    if (pid_ == 0) {
      const int fd = ::open((dir_ + "/nginx.log").c_str(), O_WRONLY | O_CREAT | O_APPEND, 0600);
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      const std::string prefix = dir_ + "/nginx", conf = dir_ + "/nginx.conf";
      ::execlp("nginx", "nginx", "-p", prefix.c_str(), "-c", conf.c_str(), "-g", "daemon off;",
               static_cast<char*>(nullptr));
      ::_exit(127);
    }
    httplib::Client client("127.0.0.1", port_);
    client.set_connection_timeout(0, 200000);
    for (const auto deadline = Clock::now() + std::chrono::seconds(30); Clock::now() < deadline;) {
      if (auto r = client.Get("/healthz"); r && r->status == 200) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }
  void Stop() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGQUIT);
    ::waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }
  std::string url() const { return "http://127.0.0.1:" + std::to_string(port_); }

 private:
  std::string dir_;
  int port_;
  pid_t pid_ = -1;
};

class ReplicasTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (SkipWithoutPostgres()) GTEST_SKIP() << "no PostgreSQL server for tests";
    if (std::system("nginx -v 2>/dev/null") != 0) {
      if (std::getenv("SCALESTUDY_REQUIRE_POSTGRES") != nullptr) FAIL() << "nginx is not installed";
      GTEST_SKIP() << "nginx is not installed";
    }
    dir_ = TempDir("replicas");
    json text = ProtocolServedFrom("demo_driver", dir_);
    UseLightSampler(text);
    // As with Prolific: a repeated registration (its reply lost to a kill) resumes the participant.
    text["participants"]["store_recruitment_ids"] = true;
    text["min_answer_ms"] = 0;  // the bots answer at once: more answers meet the faults
    std::ofstream(dir_ + "/protocol.json") << text.dump(2);
    protocol_ = study::LoadProtocol(dir_ + "/protocol.json").value();
    ::setenv("SCALESTUDY_ADMIN_TOKEN", "replicas-test-admin-token-0123456789", 1);
  }
  void TearDown() override {
    replicas_.clear();
    databases_.clear();
    if (!dir_.empty()) std::filesystem::remove_all(dir_);
  }

  // A new database on the test server, and `count` replicas serving the demo on it.
  const std::string& NewDatabase() {
    databases_.push_back(std::make_unique<TestDatabase>(Backend::kPostgres, "replicas"));
    return databases_.back()->target();
  }
  std::vector<ServerProcess*> StartReplicas(const std::string& database, int count,
                                            std::vector<std::string> extra = {}) {
    std::vector<ServerProcess*> started;
    for (int i = 0; i < count; ++i) {
      const int port = FreePort();
      std::vector<std::string> args = {"--protocol",
                                       dir_ + "/protocol.json",
                                       "--db",
                                       database,
                                       "--secret-file",
                                       dir_ + "/link.secret",
                                       "--port",
                                       std::to_string(port),
                                       "--allow-missing-videos",
                                       "--quiet",
                                       "--registrations-per-minute",
                                       "0",
                                       "--behind-proxy"};
      args.insert(args.end(), extra.begin(), extra.end());
      replicas_.push_back(std::make_unique<ServerProcess>(
          SCALESTUDY_BINARY, args, dir_ + "/replica" + std::to_string(replicas_.size()) + ".log",
          port));
      EXPECT_TRUE(replicas_.back()->Start()) << Log();
      started.push_back(replicas_.back().get());
    }
    return started;
  }
  std::string Log() {
    std::string text;
    for (size_t i = 0; i < replicas_.size(); ++i) {
      std::stringstream log;
      log << std::ifstream(dir_ + "/replica" + std::to_string(i) + ".log").rdbuf();
      text += "--- replica " + std::to_string(i) + "\n" + log.str();
    }
    return text;
  }
  std::int64_t Count(const std::string& database, const std::string& sql) {
    auto db = store::Database::Open(database).value();
    auto s = db->Prepare(sql).value();
    EXPECT_TRUE(s.Step().value());
    return s.ColumnInt(0);
  }

  // Every acknowledged answer of `runs` is stored exactly once in `database`, nothing else is.
  void ExpectStoredIn(const std::string& database, const std::vector<bot::BotRun>& runs) {
    auto db = store::Database::Open(database).value();
    ExpectStoredExactlyAsAcknowledged(*db, runs);
  }

  std::string dir_;
  study::Protocol protocol_;
  std::vector<std::unique_ptr<TestDatabase>> databases_;
  std::vector<std::unique_ptr<ServerProcess>> replicas_;
};

// 200 registrations at once, alternating between two replicas: 200 distinct slots, 0 to 199.
TEST_F(ReplicasTest, RegistrationsThroughTwoReplicasGetDistinctGapFreeSlots) {
  const std::string& database = NewDatabase();
  const auto replicas = StartReplicas(database, 2);
  ASSERT_EQ(replicas.size(), 2u);
  std::atomic<int> next{0}, failed{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 20; ++t)
    threads.emplace_back([&] {
      httplib::Client clients[2] = {httplib::Client(replicas[0]->url()),
                                    httplib::Client(replicas[1]->url())};
      for (int i = next++; i < 200; i = next++) {
        auto r =
            clients[i % 2].Post("/api/studies/demo_driver/participants", "{}", "application/json");
        if (!r || r->status != 201) ++failed;
      }
    });
  for (auto& thread : threads) thread.join();
  EXPECT_EQ(failed, 0) << Log();
  EXPECT_EQ(Count(database, "SELECT COUNT(DISTINCT counterbalance_slot) FROM participants"), 200);
  EXPECT_EQ(Count(database, "SELECT MIN(counterbalance_slot) FROM participants"), 0);
  EXPECT_EQ(Count(database, "SELECT MAX(counterbalance_slot) FROM participants"), 199);
  EXPECT_EQ(Count(database, "SELECT next_counterbalance_slot FROM studies"), 200);
}

// With the same --seed and the same answers, the queries do not depend on which replica served
// which request: participants bounced between two replicas on every request see exactly what
// they see served by one.
TEST_F(ReplicasTest, AParticipantBouncedBetweenReplicasIsShownTheQueriesOfOneServer) {
  const std::vector<std::string> seeded = {"--seed", "4242"};
  bot::BotOptions options;
  options.study = protocol_.study_id;
  options.participants = 3;
  options.concurrency = 1;  // registration order, hence slots and seeds, fixed
  options.seed = 77;
  const std::string& single_database = NewDatabase();
  auto single = StartReplicas(single_database, 1, seeded);
  options.url = single.at(0)->url();
  const bot::BotReport one = bot::RunBots(options, SetFor(protocol_));
  ASSERT_EQ(one.completed, 3) << bot::FormatReport(one);

  const std::string& shared_database = NewDatabase();
  auto pair = StartReplicas(shared_database, 2, seeded);
  options.url = pair.at(0)->url();
  options.bounce_urls = {pair.at(1)->url()};
  const bot::BotReport bounced = bot::RunBots(options, SetFor(protocol_));
  ASSERT_EQ(bounced.completed, 3) << bot::FormatReport(bounced);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(bounced.runs[i].queries, one.runs[i].queries) << "participant " << i;
    EXPECT_EQ(bounced.runs[i].queries.size(), 16u);  // 15 queries and the attention check
  }
}

// Two replicas behind the shipped nginx.conf, one of them SIGKILLed again and again while bots
// answer through nginx: every participant completes, and what was acknowledged is stored once.
TEST_F(ReplicasTest, ReplicasKilledMidStudyLoseNoAcknowledgedAnswer) {
  const std::string& database = NewDatabase();
  auto replicas = StartReplicas(database, 2);
  ASSERT_EQ(replicas.size(), 2u);
  const auto port_of = [](const std::string& url) {
    return std::stoi(url.substr(url.rfind(':') + 1));
  };
  NginxProcess proxy(dir_, FreePort(), {port_of(replicas[0]->url()), port_of(replicas[1]->url())});
  ASSERT_TRUE(proxy.Test()) << "nginx -t refuses the shipped configuration";
  ASSERT_TRUE(proxy.Start());
  // Media come from nginx itself, from the shared folder, with ranges.
  std::filesystem::create_directories(dir_ + "/media/demo_driver");
  std::ofstream(dir_ + "/media/demo_driver/d000.mp4") << std::string(1000, 'v');
  httplib::Client media(proxy.url());
  auto range = media.Get("/media/demo_driver/d000.mp4", {{"Range", "bytes=10-19"}});
  ASSERT_TRUE(range);
  EXPECT_EQ(range->status, 206);
  EXPECT_EQ(range->body, std::string(10, 'v'));

  std::atomic<Clock::rep> give_up_at{Clock::time_point::max().time_since_epoch().count()};
  std::atomic<bool> answering{true};
  std::vector<bot::BotRun> runs;
  std::thread bots([&] {
    for (std::uint64_t batch = 0; answering; ++batch) {
      bot::BotOptions options{proxy.url(), protocol_.study_id, 8, 4, 300 + batch};
      options.think_ms = 15;
      options.keep_trying = [&](int) {
        return Clock::now().time_since_epoch().count() < give_up_at;
      };
      const auto report = bot::RunBots(options, SetFor(protocol_));
      runs.insert(runs.end(), report.runs.begin(), report.runs.end());
    }
  });
  std::mt19937 random(11);
  std::string failure;
  int kills = 0;
  for (; kills < 8 && failure.empty(); ++kills) {
    std::this_thread::sleep_for(
        std::chrono::milliseconds(std::uniform_int_distribution<int>(300, 900)(random)));
    ServerProcess& victim = *replicas[static_cast<size_t>(kills % 2)];
    const int status = victim.Kill(SIGKILL);
    if (!WIFSIGNALED(status) || WTERMSIG(status) != SIGKILL)
      failure = "kill " + std::to_string(kills) + ": the replica had exited by itself";
    std::this_thread::sleep_for(
        std::chrono::milliseconds(std::uniform_int_distribution<int>(100, 600)(random)));
    if (failure.empty() && !victim.Start())
      failure = "restart " + std::to_string(kills) + " failed";
  }
  give_up_at =
      (Clock::now() + (failure.empty() ? std::chrono::minutes(1) : std::chrono::minutes(0)))
          .time_since_epoch()
          .count();
  answering = false;
  bots.join();
  ASSERT_EQ(failure, "") << Log();
  ASSERT_GE(runs.size(), 8u);
  ExpectStoredIn(database, runs);
  std::cout << "[ replicas ] " << kills << " SIGKILLs of a replica behind nginx, " << runs.size()
            << " participants checked\n";
}

// PostgreSQL restarted while bots answer through two replicas: requests meanwhile get 503 (the
// bots, like the pages, send them again), the replicas reconnect by themselves, and nothing
// acknowledged is lost.
TEST_F(ReplicasTest, APostgresRestartGives503AndTheReplicasReconnect) {
  const char* restart = std::getenv("SCALESTUDY_TEST_POSTGRES_RESTART");
  if (restart == nullptr || *restart == '\0') {
    if (std::getenv("SCALESTUDY_REQUIRE_POSTGRES") != nullptr)
      FAIL() << "SCALESTUDY_TEST_POSTGRES_RESTART is not set";
    GTEST_SKIP() << "no command to restart the test server (SCALESTUDY_TEST_POSTGRES_RESTART)";
  }
  const std::string& database = NewDatabase();
  auto replicas = StartReplicas(database, 2);
  ASSERT_EQ(replicas.size(), 2u);
  std::atomic<Clock::rep> give_up_at{Clock::time_point::max().time_since_epoch().count()};
  bot::BotReport report;
  std::thread bots([&] {
    bot::BotOptions options{replicas[0]->url(), protocol_.study_id, 8, 4, 500};
    options.bounce_urls = {replicas[1]->url()};
    options.think_ms = 30;
    options.keep_trying = [&](int) { return Clock::now().time_since_epoch().count() < give_up_at; };
    report = bot::RunBots(options, SetFor(protocol_));
  });
  // Once answers are flowing, restart the server under them.
  for (const auto deadline = Clock::now() + std::chrono::seconds(60);
       Count(database, "SELECT COUNT(*) FROM answers") < 10 && Clock::now() < deadline;)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const int restarted = std::system(restart);
  give_up_at = (Clock::now() + std::chrono::minutes(1)).time_since_epoch().count();
  bots.join();
  ASSERT_EQ(restarted, 0) << restart;
  int unavailable = 0;
  for (const auto& [what, count] : report.errors)
    if (what.find("status 503") != std::string::npos) unavailable += count;
  EXPECT_GT(unavailable, 0) << "no request met the restart: " << bot::FormatReport(report);
  for (const auto& [what, count] : report.errors)
    EXPECT_EQ(what.find("status 500"), std::string::npos) << what << " x" << count;
  ExpectStoredIn(database, report.runs);
  // Both replicas are still up and serve a new participant.
  for (ServerProcess* replica : replicas) {
    httplib::Client client(replica->url());
    auto r = client.Post("/api/studies/demo_driver/participants", "{}", "application/json");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 201) << r->body;
  }
  std::cout << "[ replicas ] PostgreSQL restarted: " << unavailable << " requests got 503, "
            << report.runs.size() << " participants checked\n";
}

}  // namespace
}  // namespace scalestudy::testing
