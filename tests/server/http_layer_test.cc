// The HTTP layer under the study's routes: messages, the router, the body budget, and the
// event-driven server's contracts (handlers that block never hold up the I/O threads;
// pipelined requests; HEAD; a graceful stop answers what is in flight).
#include <gtest/gtest.h>
#include <httplib.h>

#include <condition_variable>
#include <future>
#include <mutex>
#include <thread>

#include "../reliability/raw_connection.h"
#include "http/api_error.h"
#include "http/body_budget.h"
#include "http/http_server.h"
#include "http/message.h"
#include "http/router.h"
#include "study/current_step_detail.h"

namespace scalestudy::http {
namespace {

using testing::ConnectLoopback;
using testing::ReadStatus;
using testing::SendAll;

TEST(MessageTest, HeadersCompareCaseInsensitivelyAndQueryParamsAreDecoded) {
  Request request;
  request.headers = {{"Content-Type", "application/json"}, {"X-Twice", "1"}, {"x-twice", "2"}};
  request.query = "a=1&bom=1&name=J%C3%BCrgen+M&empty&bad=%zz";
  EXPECT_EQ(request.Header("content-type"), "application/json");
  EXPECT_EQ(request.Header("X-TWICE"), "1");
  EXPECT_FALSE(request.HasHeader("Range"));
  EXPECT_EQ(request.QueryParam("bom"), "1");
  EXPECT_EQ(request.QueryParam("name"), "J\xC3\xBCrgen M");
  EXPECT_EQ(request.QueryParam("empty"), "");
  EXPECT_EQ(request.QueryParam("bad"), "%zz");  // an invalid escape stays as sent
  EXPECT_EQ(request.QueryParam("missing"), "");
  EXPECT_EQ(PercentDecode("/p/a%2Fb+c%", false), "/p/a/b+c%");

  Response response;
  response.SetHeader("Referrer-Policy", "no-referrer");
  response.SetHeader("referrer-policy", "same-origin");
  response.AddHeader("Set-Cookie", "a=1");
  response.AddHeader("Set-Cookie", "b=2");
  int policies = 0, cookies = 0;
  for (const auto& [name, value] : response.headers) {
    policies += EqualsIgnoringCase(name, "Referrer-Policy");
    cookies += name == "Set-Cookie";
  }
  EXPECT_EQ(policies, 1);
  EXPECT_EQ(response.Header("Referrer-Policy"), "same-origin");
  EXPECT_EQ(cookies, 2);
}

// The one mapping of the services' status codes to HTTP, and the error body's shape.
TEST(ApiErrorTest, EachCodeHasItsStatusAndTheDetailJoinsTheBody) {
  EXPECT_EQ(HttpStatusOf(base::StatusCode::kInvalidArgument), 422);
  EXPECT_EQ(HttpStatusOf(base::StatusCode::kNotFound), 404);
  EXPECT_EQ(HttpStatusOf(base::StatusCode::kPermissionDenied), 403);
  EXPECT_EQ(HttpStatusOf(base::StatusCode::kConflict), 409);
  EXPECT_EQ(HttpStatusOf(base::StatusCode::kTooManyRequests), 429);
  EXPECT_EQ(HttpStatusOf(base::StatusCode::kUnavailable), 503);
  EXPECT_EQ(HttpStatusOf(base::StatusCode::kInternal), 500);
  Response res;
  SendStatus(res, base::Status::Conflict("step_id", "already answered")
                      .WithDetail(study::CurrentStepDetail{nlohmann::json{{"id", "abc"}}}));
  EXPECT_EQ(res.status, 409);
  const auto body = nlohmann::json::parse(res.body);
  EXPECT_EQ(body["error"]["field"], "step_id");
  EXPECT_EQ(body["error"]["message"], "already answered");
  EXPECT_EQ(body["current"]["id"], "abc");
  EXPECT_EQ(res.Header("Cache-Control"), "no-store");
}

TEST(RouterTest, RoutesByMethodAndWholePathWithCapturesErrorsAndPreRouting) {
  Router router;
  router.Get(R"(/items/([0-9]+))", [](const Request& req, Response& res) {
    res.SetContent("item " + req.captures[1], "text/plain");
  });
  router.Post("/boom", [](const Request&, Response&) { throw std::runtime_error("bug"); });
  router.Get(
      "/files", [](const Request&, Response& res) { res.status = 416; }, RunOn::kIoThread);
  router.SetPreRouting([](const Request& req, Response& res) {
    if (req.Header("X-Blocked").empty()) return false;
    res.status = 429;
    return true;
  });
  router.SetErrorBody([](const Request&, Response& res) {
    res.SetContent("error " + std::to_string(res.status), "text/plain");
  });

  auto answer = [&](const std::string& method, const std::string& path, HeaderList headers = {}) {
    Request req;
    req.method = method;
    req.path = path;
    req.headers = std::move(headers);
    const Router::Route* route = router.Find(req);
    Response res;
    router.Handle(route, req, res);
    return std::make_pair(std::move(res), Router::WhereToRun(route));
  };
  auto [item, item_runs] = answer("GET", "/items/42");
  EXPECT_EQ(item.status, 200);
  EXPECT_EQ(item.body, "item 42");
  EXPECT_EQ(item_runs, RunOn::kWorkers);                         // the default: a handler may block
  EXPECT_EQ(answer("HEAD", "/items/42").first.body, "item 42");  // HEAD is the GET route
  EXPECT_EQ(answer("GET", "/items/42/more").first.status, 404);  // the whole path must match
  EXPECT_EQ(answer("POST", "/items/42").first.body, "error 404");
  auto [boom, boom_runs] = answer("POST", "/boom");
  EXPECT_EQ(boom.status, 500);
  EXPECT_EQ(boom.body, R"({"error":{"field":"","message":"internal error"}})");
  auto [files, files_runs] = answer("GET", "/files");
  EXPECT_EQ(files.body, "error 416");
  EXPECT_EQ(files_runs, RunOn::kIoThread);
  EXPECT_EQ(answer("GET", "/items/1", {{"X-Blocked", "1"}}).first.status, 429);
  EXPECT_EQ(answer("GET", "/nothing").second, RunOn::kIoThread);
}

TEST(BodyBudgetTest, GrantsInArrivalOrderAndNeverLetsASmallRequestOvertake) {
  BodyBudget budget(100);
  std::vector<std::string> granted;
  budget.Acquire(60, [&] { granted.push_back("a60"); });
  budget.Acquire(60, [&] { granted.push_back("b60"); });  // waits: 40 free
  budget.Acquire(10, [&] { granted.push_back("c10"); });  // fits, but b came first
  EXPECT_EQ(granted, (std::vector<std::string>{"a60"}));
  budget.Release(60);  // b and c now fit together (100)
  EXPECT_EQ(granted, (std::vector<std::string>{"a60", "b60", "c10"}));
  budget.Acquire(40, [&] { granted.push_back("d40"); });  // 30 free: waits
  EXPECT_EQ(granted.size(), 3u);
  budget.Release(10);
  EXPECT_EQ(granted.back(), "d40");
}

// A server on an ephemeral port with `router`, run on its own thread.
class RunningServer {
 public:
  RunningServer(const Router& router, HttpServerOptions options) : server_(router, options) {
    port_ = server_.Bind("127.0.0.1", 0).value();
    thread_ = std::thread([this] { server_.Run(); });
  }
  ~RunningServer() {
    server_.Stop();
    thread_.join();
  }
  int port() const { return port_; }
  HttpServer& server() { return server_; }
  void Join() { thread_.join(); }

 private:
  HttpServer server_;
  int port_ = 0;
  std::thread thread_;
};

// Holds handlers until opened.
class Gate {
 public:
  void Wait() {
    std::unique_lock lock(mutex_);
    ++waiting_;
    changed_.notify_all();
    changed_.wait(lock, [&] { return open_; });
  }
  void WaitForWaiters(int n) {
    std::unique_lock lock(mutex_);
    changed_.wait(lock, [&] { return waiting_ >= n; });
  }
  void Open() {
    std::lock_guard lock(mutex_);
    open_ = true;
    changed_.notify_all();
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  int waiting_ = 0;
  bool open_ = false;
};

TEST(HttpServerTest, BusyWorkersDoNotHoldUpTheIoThreadsAndPipelinedRequestsAreAnsweredInOrder) {
  Gate gate;
  Router router;
  router.Get("/slow", [&](const Request&, Response& res) {
    gate.Wait();
    res.SetContent("slow", "text/plain");
  });
  router.Get(
      "/fast", [](const Request& req, Response& res) { res.SetContent(req.query, "text/plain"); },
      RunOn::kIoThread);
  HttpServerOptions options;
  options.io_threads = 1;
  options.worker_threads = 2;
  RunningServer running(router, options);

  // Both workers blocked, two more slow requests queued behind them.
  std::vector<std::future<int>> slow;
  for (int i = 0; i < 4; ++i)
    slow.push_back(std::async(std::launch::async, [&] {
      httplib::Client client("127.0.0.1", running.port());
      auto r = client.Get("/slow");
      return r ? r->status : -1;
    }));
  gate.WaitForWaiters(2);
  // The I/O thread still answers, three pipelined requests on one connection in order.
  const int fd = ConnectLoopback(running.port());
  ASSERT_TRUE(
      SendAll(fd,
              "GET /fast?1 HTTP/1.1\r\nHost: t\r\n\r\nGET /fast?2 HTTP/1.1\r\nHost: t\r\n\r\n"
              "HEAD /fast?3 HTTP/1.1\r\nHost: t\r\nConnection: close\r\n\r\n"));
  std::string replies;
  char buffer[4096];
  for (ssize_t n; (n = ::recv(fd, buffer, sizeof(buffer), 0)) > 0;) replies.append(buffer, n);
  ::close(fd);
  const size_t first = replies.find("\r\n\r\n1HTTP/1.1 200");
  EXPECT_NE(first, std::string::npos) << replies;
  EXPECT_NE(replies.find("\r\n\r\n2HTTP/1.1 200", first), std::string::npos) << replies;
  // HEAD: the GET's length, no body, then the close the client asked for.
  EXPECT_NE(replies.rfind("Content-Length: 1\r\n"), std::string::npos);
  EXPECT_EQ(replies.substr(replies.size() - 4), "\r\n\r\n") << replies;
  gate.Open();
  for (auto& s : slow) EXPECT_EQ(s.get(), 200);
}

TEST(HttpServerTest, StopAnswersTheRequestsInFlightThenRunReturns) {
  Gate gate;
  Router router;
  router.Post("/answer", [&](const Request& req, Response& res) {
    gate.Wait();
    res.SetContent("stored " + req.body, "text/plain");
  });
  HttpServer server(router, HttpServerOptions{});
  const int port = server.Bind("127.0.0.1", 0).value();
  std::thread runner([&] { server.Run(); });
  auto reply = std::async(std::launch::async, [&] {
    httplib::Client client("127.0.0.1", port);
    auto r = client.Post("/answer", "42", "text/plain");
    return r ? std::to_string(r->status) + " " + r->body : std::string("no reply");
  });
  gate.WaitForWaiters(1);
  const int idle = ConnectLoopback(port);  // an idle connection: closed by Stop()
  server.Stop();
  EXPECT_EQ(ReadStatus(idle, std::chrono::seconds(30)), -1);
  ::close(idle);
  gate.Open();
  EXPECT_EQ(reply.get(), "200 stored 42");
  runner.join();  // returns without waiting out the grace period
  EXPECT_EQ(server.open_connections(), 0);
}

TEST(HttpServerTest, AmbiguousOrMissingFramingIsRefusedAndTheConnectionClosed) {
  Router router;
  int handled = 0;
  router.Post("/answer", [&](const Request&, Response& res) {
    ++handled;
    res.SetContent("stored", "text/plain");
  });
  RunningServer running(router, HttpServerOptions{});
  const std::string head = "POST /answer HTTP/1.1\r\nHost: t\r\n";
  const std::pair<std::string, int> cases[] = {
      // Both framings (request smuggling): refused, not guessed.
      {head + "Content-Length: 2\r\nTransfer-Encoding: chunked\r\n\r\n2\r\n{}\r\n0\r\n\r\n", 400},
      {head + "Content-Length: 2\r\nContent-Length: 3\r\n\r\n{} ", 400},
      {head + "\r\n{}", 411},  // no length: not read until the client closes
      {head + "Content-Length: 65537\r\n\r\n", 413},
      {head + "X-Nul: a" + std::string(1, '\0') + "b\r\n\r\n", 400},
      {"GET /" + std::string(17 * 1024, 'a') + " HTTP/1.1\r\n\r\n", 431},
  };
  for (const auto& [request, status] : cases) {
    const int fd = ConnectLoopback(running.port());
    SendAll(fd, request);
    EXPECT_EQ(ReadStatus(fd, std::chrono::seconds(30)), status) << request.substr(0, 120);
    // Then the server closes (after dropping what else comes for a moment).
    char buffer[4096];
    ssize_t n;
    while ((n = ::recv(fd, buffer, sizeof(buffer), 0)) > 0) {
    }
    EXPECT_EQ(n, 0);
    ::close(fd);
  }
  EXPECT_EQ(handled, 0);
}

}  // namespace
}  // namespace scalestudy::http
