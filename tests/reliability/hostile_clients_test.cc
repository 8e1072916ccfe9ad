// `scalestudy serve` against clients that try to exhaust it (issue 13): bodies and headers far
// beyond the limits in every framing, a thousand uploads at once, ten thousand idle connections,
// slowloris senders and busy keep-alive clients, while a participant plays the study. The server
// runs as its own process, so its memory and CPU are its own (/proc).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <fstream>
#include <optional>
#include <thread>
#include <vector>

#include "../server/test_server.h"
#include "bot/study_bot.h"
#include "environments/set_files.h"
#include "raw_connection.h"
#include "server_process.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;
using std::chrono::milliseconds;
using std::chrono::seconds;

constexpr std::int64_t kMiB = 1024 * 1024;

// Under AddressSanitizer freed memory stays in quarantine (up to 256 MiB) and every allocation
// has shadow, so the server's RSS says nothing about its buffers; sanitized code is also several
// times slower.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define SCALESTUDY_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define SCALESTUDY_SANITIZED 1
#endif
#endif
#ifdef SCALESTUDY_SANITIZED
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif

class HostileClientsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = TempDir("hostile");
    json text = ProtocolServedFrom("demo_driver", dir_);
    UseLightSampler(text);
    text["min_answer_ms"] = 0;  // the bot answers at once
    std::ofstream(dir_ + "/protocol.json") << text.dump(2);
    protocol_ = study::LoadProtocol(dir_ + "/protocol.json").value();
    port_ = FreePort();
    open_files_ = RaiseOpenFiles();
  }
  void TearDown() override {
    server_.reset();
    std::filesystem::remove_all(dir_);
  }

  void StartServer(std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {"--protocol",
                                     dir_ + "/protocol.json",
                                     "--db",
                                     dir_ + "/study.sqlite3",
                                     "--port",
                                     std::to_string(port_),
                                     "--allow-missing-videos",
                                     "--quiet",
                                     "--registrations-per-minute",
                                     "0"};
    args.insert(args.end(), extra.begin(), extra.end());
    server_ = std::make_unique<ServerProcess>(SCALESTUDY_BINARY, args, dir_ + "/serve.log", port_);
    ASSERT_TRUE(server_->Start()) << "the server did not start; see " << dir_ << "/serve.log";
  }

  // A new participant's token and the id of its first step (consent).
  std::pair<std::string, std::string> Participant() {
    httplib::Client api(server_->url());
    auto created = api.Post("/api/studies/demo_driver/participants", "{}", "application/json");
    EXPECT_TRUE(created && created->status == 201);
    const std::string token = json::parse(created->body)["token"];
    auto step = api.Get("/api/participants/" + token + "/step");
    return {token, json::parse(step->body)["id"]};
  }

  // Sends `head` then `filler` bytes (in pieces of `piece`, each wrapped by `wrap`) then `tail`
  // on one connection, while watching for the reply; returns its status (-1: none within a
  // minute). The sender stops when the server answers or closes.
  int SendHuge(const std::string& head, std::int64_t filler, const std::string& piece,
               const std::function<std::string(const std::string&)>& wrap,
               const std::string& tail) {
    const int fd = ConnectLoopback(port_);
    EXPECT_GE(fd, 0);
    std::atomic<bool> answered{false};
    std::thread sender([&] {
      if (!SendAll(fd, head)) return;
      const std::string wrapped = wrap(piece);
      for (std::int64_t sent = 0; sent < filler && !answered; sent += piece.size())
        if (!SendAll(fd, wrapped)) return;
      SendAll(fd, tail);
    });
    const int status = ReadStatus(fd, std::chrono::minutes(1));
    answered = true;
    ::shutdown(fd, SHUT_RDWR);
    sender.join();
    ::close(fd);
    return status;
  }

  std::string dir_;
  study::Protocol protocol_;
  int port_ = 0;
  long open_files_ = 0;
  std::unique_ptr<ServerProcess> server_;
};

// The server's peak resident memory while `work` runs, sampled every 5 ms.
std::int64_t PeakResidentDuring(pid_t pid, const std::function<void()>& work) {
  std::atomic<bool> done{false};
  std::atomic<std::int64_t> peak{ResidentBytes(pid)};
  std::thread sampler([&] {
    while (!done) {
      peak = std::max(peak.load(), ResidentBytes(pid));
      std::this_thread::sleep_for(milliseconds(5));
    }
  });
  work();
  done = true;
  sampler.join();
  return std::max(peak.load(), ResidentBytes(pid));
}

TEST_F(HostileClientsTest, EveryFramingIsLimitedBeforeBufferingAndMemoryStaysBounded) {
  StartServer();
  const auto [token, consent] = Participant();
  const std::string step = "/api/participants/" + token + "/steps/" + consent;
  const std::int64_t before = ResidentBytes(server_->pid());

  int chunked = 0, long_line = 0;
  std::vector<int> uploads;
  const std::int64_t peak = PeakResidentDuring(server_->pid(), [&] {
    // 300 MB of chunked JSON to the registration: 413 once it passes 64 KiB.
    chunked = SendHuge(
        "POST /api/studies/demo_driver/participants HTTP/1.1\r\nHost: t\r\n"
        "Content-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n",
        300'000'000, std::string(64 * 1024, ' '),
        [](const std::string& piece) { return "10000\r\n" + piece + "\r\n"; }, "0\r\n\r\n");
    // A single 64 MiB request line: 431 once it passes 16 KiB.
    long_line = SendHuge(
        "GET /", 64 * kMiB, std::string(64 * 1024, 'a'),
        [](const std::string& piece) { return piece; }, " HTTP/1.1\r\nHost: t\r\n\r\n");
    // A thousand 60 KiB answers at once, all sent before any reply is read: each is read,
    // parsed and refused by the engine (422), nothing stored.
    const std::string body = json{{"response", {{"consent", std::string(60 * 1024, 'x')}}}}.dump();
    const std::string request = "POST " + step +
                                " HTTP/1.1\r\nHost: t\r\nContent-Type: application/json\r\n"
                                "Content-Length: " +
                                std::to_string(body.size()) + "\r\n\r\n" + body;
    const int count = static_cast<int>(std::min<long>(1000, (open_files_ - 200) / 2));
    std::vector<int> fds;
    for (int i = 0; i < count; ++i) fds.push_back(ConnectLoopback(port_));
    std::vector<std::thread> senders;
    for (int t = 0; t < 4; ++t)
      senders.emplace_back([&, t] {
        for (int i = t; i < count; i += 4) SendAll(fds[i], request);
      });
    for (auto& s : senders) s.join();
    for (int fd : fds) {
      uploads.push_back(ReadStatus(fd, std::chrono::minutes(2)));
      ::close(fd);
    }
  });
  EXPECT_EQ(chunked, 413);
  EXPECT_EQ(long_line, 431);
  ASSERT_FALSE(uploads.empty());
  EXPECT_EQ(std::count(uploads.begin(), uploads.end(), 422), static_cast<long>(uploads.size()))
      << "first status: " << uploads.front();
  std::printf("resident memory: %.1f MiB before, %.1f MiB at the peak (%zu uploads at once)\n",
              before / double(kMiB), peak / double(kMiB), uploads.size());
  if (!kSanitized) {
    EXPECT_LT(peak - before, 64 * kMiB);
  }

  // The server still serves, and the consent step is still unanswered.
  httplib::Client api(server_->url());
  auto current = api.Get("/api/participants/" + token + "/step");
  ASSERT_TRUE(current);
  EXPECT_EQ(json::parse(current->body)["id"], consent);
  // A POST without any length is refused (411), not read until the client closes.
  const int fd = ConnectLoopback(port_);
  SendAll(fd, "POST " + step + " HTTP/1.1\r\nHost: t\r\nContent-Type: application/json\r\n\r\n{}");
  EXPECT_EQ(ReadStatus(fd, seconds(30)), 411);
  ::close(fd);
}

TEST_F(HostileClientsTest, IdleSlowAndBusyConnectionsDoNotStopAParticipant) {
  // Idle connections may stay two minutes here (so that they are still open when the CPU is
  // measured); a request must arrive within 4 s of its first byte.
  StartServer({"--keep-alive-timeout", "120", "--request-deadline", "4"});
  // Scaled down only where the open-file limit does not allow 12,000 connections per process.
  const double scale = std::min(1.0, (open_files_ - 500) / 12'000.0);
  const int idle_count = static_cast<int>(10'000 * scale);
  const int slow_count = static_cast<int>(1'000 * scale);
  const int busy_count = static_cast<int>(1'000 * scale);
  std::printf("connections: %d idle, %d slowloris, %d keep-alive (open-file limit %ld)\n",
              idle_count, slow_count, busy_count, open_files_);

  std::vector<int> idle, slow, busy;
  for (int i = 0; i < idle_count; ++i) idle.push_back(ConnectLoopback(port_));
  for (int i = 0; i < slow_count; ++i) slow.push_back(ConnectLoopback(port_));
  for (int i = 0; i < busy_count; ++i) busy.push_back(ConnectLoopback(port_));
  ASSERT_EQ(std::count(idle.begin(), idle.end(), -1), 0);
  ASSERT_EQ(std::count(slow.begin(), slow.end(), -1) + std::count(busy.begin(), busy.end(), -1), 0);

  // The server accepts in arrival order: once the last connection is answered, all are open.
  SendAll(busy.back(), "GET /healthz HTTP/1.1\r\nHost: t\r\n\r\n");
  ASSERT_EQ(ReadStatus(busy.back(), seconds(60)), 200);
  DrainOpen(busy.back());

  std::atomic<bool> stop{false};
  // Slowloris: a request line, then one header byte every 2 s on each connection.
  for (int fd : slow) SendAll(fd, "GET /healthz HTTP/1.1\r\nX-Slow: ");
  const auto slow_started = std::chrono::steady_clock::now();
  std::thread slowloris([&] {
    while (!stop) {
      for (int fd : slow) SendAll(fd, "x");
      for (int i = 0; i < 20 && !stop; ++i) std::this_thread::sleep_for(milliseconds(100));
    }
  });
  // Keep-alive clients: each asks for /healthz on its own connection every 3 s, the clients
  // spread over those 3 s as independent users are.
  std::atomic<int> busy_answers{0}, busy_failures{0};
  std::thread keep_alive([&] {
    while (!stop) {
      const auto round = std::chrono::steady_clock::now();
      for (size_t i = 0; i < busy.size() && !stop; ++i) {
        SendAll(busy[i], "GET /healthz HTTP/1.1\r\nHost: t\r\n\r\n");
        if (ReadStatus(busy[i], seconds(10)) == 200)
          ++busy_answers;
        else
          ++busy_failures;
        DrainOpen(busy[i]);  // the rest of the reply
        std::this_thread::sleep_until(round + i * milliseconds(3000) / busy.size());
      }
      std::this_thread::sleep_until(round + seconds(3));
    }
  });
  // Probes, as a load balancer's health check: a new connection every 100 ms.
  std::vector<double> probe_ms;
  int probe_failures = 0;
  std::thread prober([&] {
    while (!stop) {
      const auto start = std::chrono::steady_clock::now();
      httplib::Client client(server_->url());
      client.set_connection_timeout(5);
      client.set_read_timeout(5);
      auto r = client.Get("/healthz");
      if (!r || r->status != 200)
        ++probe_failures;
      else
        probe_ms.push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                .count());

      std::this_thread::sleep_for(milliseconds(100));
    }
  });

  // Meanwhile a participant plays the whole study.
  bot::BotOptions options{server_->url(), protocol_.study_id, 1, 1, 7};
  const auto report = bot::RunBots(options, SetFor(protocol_));
  EXPECT_EQ(report.completed, 1) << bot::FormatReport(report);
  // The slowloris connections are closed by the deadline (4 s from their first byte).
  while (std::chrono::steady_clock::now() - slow_started < seconds(7))
    std::this_thread::sleep_for(milliseconds(100));
  stop = true;
  slowloris.join();
  keep_alive.join();
  prober.join();

  int slow_closed = 0;
  for (int fd : slow) slow_closed += DrainOpen(fd) ? 0 : 1;
  EXPECT_EQ(slow_closed, slow_count);
  EXPECT_EQ(busy_failures, 0);
  EXPECT_GT(busy_answers, 0);
  ASSERT_FALSE(probe_ms.empty());
  EXPECT_EQ(probe_failures, 0);
  std::sort(probe_ms.begin(), probe_ms.end());
  const double p99 = probe_ms[static_cast<size_t>(0.99 * (probe_ms.size() - 1))];
  std::printf(
      "/healthz probes: %zu, p50 %.1f ms, p99 %.1f ms, max %.1f ms; keep-alive answers %d\n",
      probe_ms.size(), probe_ms[probe_ms.size() / 2], p99, probe_ms.back(), busy_answers.load());
  // The target is 50 ms on a quiet machine (bench/browser_load); here only what a loaded machine
  // or a sanitizer build cannot miss: the thread-per-connection server took seconds or never
  // answered.
  EXPECT_LT(probe_ms.back(), kSanitized ? 5000.0 : 1000.0);

  // Only the idle connections are left: they cost no CPU (no thread, no polling).
  for (int fd : busy) ::close(fd);
  for (int fd : slow) ::close(fd);
  std::this_thread::sleep_for(milliseconds(500));
  const double cpu_before = CpuSeconds(server_->pid());
  std::this_thread::sleep_for(seconds(3));
  const double cpu_share = (CpuSeconds(server_->pid()) - cpu_before) / 3.0;
  std::printf("CPU with %d idle connections: %.2f %% of a core\n", idle_count, 100 * cpu_share);
  EXPECT_LT(cpu_share, 0.2);
  int idle_open = 0;
  for (int fd : idle) idle_open += DrainOpen(fd) ? 1 : 0;
  EXPECT_EQ(idle_open, idle_count);
  for (int fd : idle) ::close(fd);
}

TEST_F(HostileClientsTest, IdleConnectionsCloseAfterTheKeepAliveTimeoutAndTheCapAnswers503) {
  // 3 s: long enough that all 50 are open before the first times out, on a loaded machine too
  // (at 1 s, a sanitized build under a full test run once timed some out first, so the 51st was
  // let in).
  StartServer({"--keep-alive-timeout", "3", "--max-connections", "50"});
  std::vector<int> fds;
  const auto opened = std::chrono::steady_clock::now();
  for (int i = 0; i < 50; ++i) fds.push_back(ConnectLoopback(port_));
  // The 51st connection gets a 503 at once, and the reason in the log.
  const int extra = ConnectLoopback(port_);
  EXPECT_EQ(ReadStatus(extra, seconds(10)), 503);
  ::close(extra);
  // The idle ones are closed after the timeout, not before: each one's close is seen by polling,
  // and none may come sooner than the timeout (less a margin for the clocks' granularity).
  std::vector<std::optional<std::chrono::steady_clock::duration>> closed_after(fds.size());
  const auto deadline = opened + seconds(15);
  while (std::chrono::steady_clock::now() < deadline &&
         std::count(closed_after.begin(), closed_after.end(), std::nullopt) > 0) {
    for (size_t i = 0; i < fds.size(); ++i)
      if (!closed_after[i] && !DrainOpen(fds[i]))
        closed_after[i] = std::chrono::steady_clock::now() - opened;
    std::this_thread::sleep_for(milliseconds(20));
  }
  for (size_t i = 0; i < fds.size(); ++i) {
    ASSERT_TRUE(closed_after[i]) << "connection " << i << " still open after 15 s";
    EXPECT_GE(*closed_after[i], milliseconds(2900)) << "connection " << i << " closed too soon";
  }
  for (int fd : fds) ::close(fd);
  httplib::Client api(server_->url());
  auto health = api.Get("/healthz");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
  std::ifstream log(dir_ + "/serve.log");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("connection limit reached (50 open)"), std::string::npos) << text;
}

}  // namespace
}  // namespace scalestudy::testing
