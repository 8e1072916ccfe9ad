// An acknowledged answer is on the disk: every answer's commit synced the write-ahead log before
// the server produced its 200 (synchronous = FULL), seen through a VFS that counts the syncs.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "test_server.h"
#include "test_vfs.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;

TEST(DurabilityTest, EveryAcknowledgedAnswerWasSyncedBeforeTheReply) {
  const std::string dir = TempDir("durability");
  const TestVfs counter;  // before any connection opens
  const study::Protocol protocol = ShippedProtocol("demo_driver");
  TestServer server(protocol, dir + "/study.sqlite3", dir);
  httplib::Client client(server.url());
  auto post = [&](const std::string& path, const json& body) {
    auto r = client.Post(path, body.dump(), "application/json");
    EXPECT_TRUE(r) << path;
    return r ? json::parse(r->body) : json();
  };
  const std::string token = post("/api/studies/demo_driver/participants", json::object())["token"];
  json step = json::parse(client.Get("/api/participants/" + token + "/step")->body);
  int answers = 0;
  while (step["kind"] != "complete") {
    json response = json::object();
    if (step["kind"] == "consent") response = {{"consent", true}};
    if (step["kind"] == "quiz") {
      json chosen;
      for (const auto& q : protocol.quiz) chosen[q.id] = q.correct;
      response = {{"attempt", 1}, {"answers", chosen}};
    }
    if (step["kind"] == "query") response = {{"value", 0.0}};
    if (step["kind"] == "rating") response = {{"rating", 3}};
    // One client, one request at a time: the syncs between sending and the reply are this
    // answer's. Without synchronous = FULL a WAL commit does not sync at all.
    const int before = counter.wal_syncs();
    const json reply =
        post("/api/participants/" + token + "/steps/" + step["id"].get<std::string>(),
             {{"response", response}});
    ASSERT_TRUE(reply.contains("next")) << reply;
    EXPECT_GE(counter.wal_syncs() - before, 1) << "answer to a " << step["kind"] << " step";
    step = reply["next"];
    ++answers;
  }
  EXPECT_EQ(answers, 22);  // the demo's steps but the last, its attention check included
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace scalestudy::testing
