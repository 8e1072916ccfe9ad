// When the database cannot be written (here: a VFS whose writes fail as on a full disk), each
// route's 503 says what happened and what to do in its own words and shows no SQL or SQLite
// message to the client; the details are in the server's log; nothing is stored, and the same
// requests succeed once the disk works again.
#include <gtest/gtest.h>

#include <mutex>
#include <nlohmann/json.hpp>

#include "test_server.h"
#include "test_vfs.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;

// Words of the database layer that must not reach a client.
constexpr const char* kInternals[] = {
    "SQL",   "sql",    "INSERT",       "UPDATE",           "SELECT",
    "BEGIN", "COMMIT", "disk is full", "database or disk", "constraint"};

TEST(StorageErrorTest, RepliesSayWhatFailedInTheRoutesWordsAndTheLogHasTheDetails) {
  const std::string dir = TempDir("storage_error");
  TestVfs disk;
  std::mutex mutex;
  std::string log;
  TestServerOptions options;
  options.error_log = [&](const std::string& line) {
    std::lock_guard lock(mutex);
    log += line + "\n";
  };
  study::Protocol protocol = ShippedProtocol("demo_driver");
  protocol.allow_withdrawal = true;
  TestServer server(protocol, dir + "/study.sqlite3", dir, options);
  httplib::Client client(server.url());
  const std::string registration = "/api/studies/demo_driver/participants";
  const std::string token =
      json::parse(client.Post(registration, "{}", "application/json")->body)["token"];
  const json step = json::parse(client.Get("/api/participants/" + token + "/step")->body);
  const std::string answer =
      "/api/participants/" + token + "/steps/" + step["id"].get<std::string>();
  const std::string consent = R"({"response": {"consent": true}})";

  disk.FailWrites(true);
  const std::vector<std::tuple<std::string, httplib::Result, std::string>> failed = [&] {
    std::vector<std::tuple<std::string, httplib::Result, std::string>> out;
    out.emplace_back("registration", client.Post(registration, "{}", "application/json"),
                     "registration is not possible right now");
    out.emplace_back("answer", client.Post(answer, consent, "application/json"),
                     "the answer could not be saved");
    out.emplace_back("withdrawal",
                     client.Post("/api/participants/" + token + "/withdraw", R"({"confirm": true})",
                                 "application/json"),
                     "your withdrawal could not be completed");
    return out;
  }();
  disk.FailWrites(false);
  for (const auto& [route, result, words] : failed) {
    ASSERT_TRUE(result) << route;
    EXPECT_EQ(result->status, 503) << route;
    const std::string message = json::parse(result->body)["error"]["message"];
    EXPECT_EQ(message.find(words), 0u) << route << ": " << message;
    for (const char* internal : kInternals)
      EXPECT_EQ(message.find(internal), std::string::npos) << route << ": " << message;
  }
  {
    std::lock_guard lock(mutex);
    EXPECT_NE(log.find("storage error (registration)"), std::string::npos) << log;
    EXPECT_NE(log.find("storage error (saving an answer)"), std::string::npos) << log;
    EXPECT_NE(log.find("storage error (withdrawal)"), std::string::npos) << log;
    EXPECT_NE(log.find("database or disk is full"), std::string::npos) << log;
  }
  // Nothing was stored, and the same requests go through now.
  EXPECT_EQ(CountRows(dir + "/study.sqlite3", "participants"), 1);
  EXPECT_EQ(client.Post(answer, consent, "application/json")->status, 200);
  EXPECT_EQ(client.Post(registration, "{}", "application/json")->status, 201);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace scalestudy::testing
