// Protocol versions (study/protocol_versions.h): which changes may become a version, and a
// protocol edited mid-study, walked through the HTTP API: the participants of before finish on
// their version, new ones get the new one, and the export and the analysis say which.
#include "study/protocol_versions.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "api_client.h"
#include "cli/commands.h"
#include "store/account_store.h"
#include "store/database.h"
#include "store/study_export.h"
#include "study/steps/step_type.h"
#include "study/token.h"
#include "test_server.h"
#include "test_study.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;

json DemoJson() {
  return json::parse(
      std::ifstream(std::string(SCALESTUDY_SOURCE_DIR) + "/study_protocols/demo_driver.json"));
}

study::Protocol Parsed(const json& text) {
  auto parsed = study::ParseProtocol(text.dump(), "test.json",
                                     std::string(SCALESTUDY_SOURCE_DIR) + "/study_protocols");
  if (!parsed.ok()) ADD_FAILURE() << parsed.status().message();
  return parsed.ok() ? std::move(parsed).value() : study::Protocol{};
}

TEST(ProtocolVersionsTest, AChangeThatBreaksStoredAnswersIsNamed) {
  const json demo = DemoJson();
  const study::Protocol served = Parsed(demo);
  auto breaking = [&](const std::function<void(json&)>& edit) {
    json changed = demo;
    edit(changed);
    return study::BreakingChange(served, Parsed(changed)).value_or("");
  };
  // Harmless: texts, a new survey field, a block added after the others, more queries.
  EXPECT_EQ(breaking([](json& p) { p["instructions"] = "Fixed a typo."; }), "");
  EXPECT_EQ(breaking([](json& p) {
              p["post_survey"].push_back({{"id", "remarks"},
                                          {"label", "Anything else?"},
                                          {"type", "text"},
                                          {"required", false}});
            }),
            "");
  EXPECT_EQ(breaking([](json& p) {
              json extra = p["blocks"][0];
              extra["id"] = "scale_again";
              p["blocks"].push_back(extra);
            }),
            "");
  EXPECT_EQ(breaking([](json& p) { p["blocks"][0]["queries"] = 12; }), "");
  // Breaking: each named with the block and what changed.
  EXPECT_EQ(breaking([](json& p) { p["blocks"].erase(1); }),
            "block 'soft_information' (position 2) was removed");
  EXPECT_EQ(breaking([](json& p) { std::swap(p["blocks"][0], p["blocks"][1]); }),
            "block 'scale_information' moved from position 1 to position 2 (stored block orders "
            "name blocks by position; add new blocks after the existing ones)");
  EXPECT_EQ(breaking([](json& p) {
              p["blocks"][0]["feedback"] = {{"type", "soft_choice"}};
            }),
            "block 'scale_information' changed its feedback type from scale to soft_choice");
  EXPECT_EQ(breaking([](json& p) { p["blocks"][0]["feedback"]["epsilon"] = 0.2; }),
            "block 'scale_information' changed its feedback's epsilon from 0.1 to 0.2 (stored "
            "levels are on the old grid)");
  EXPECT_EQ(breaking([](json& p) {
              p["blocks"][1]["role"] = "validation";
              p["blocks"][1].erase("algorithm");
            }),
            "block 'soft_information' changed its role from learning to validation");
}

TEST(ProtocolVersionsTest, LearningDifferencesAreFoundAsWritten) {
  const json demo = DemoJson();
  auto difference = [&](const std::function<void(json&)>& edit) {
    json changed = demo;
    edit(changed);
    return study::LearningDifference(Parsed(demo), Parsed(changed)).value_or("");
  };
  EXPECT_EQ(difference([](json& p) { p["instructions"] = "Other words."; }), "");
  EXPECT_EQ(difference([](json& p) { p["blocks"][0]["queries"] = 12; }),
            "block 'scale_information' (\"queries\": 5 vs 12)");
  EXPECT_EQ(difference([](json& p) { p["model"]["sigma"] = 0.2; }).substr(0, 17),
            "the model (\"sigma");
  EXPECT_EQ(difference([](json& p) {
              json extra = p["blocks"][0];
              extra["id"] = "scale_again";
              p["blocks"].push_back(extra);
            }),
            "block 'scale_again' (position 4) is in only one of them");
}

// The fingerprint changes with any feature value, id or name, and not otherwise.
TEST(ProtocolVersionsTest, TheTrajectorySetFingerprintSeesEveryValue) {
  const learner::TrajectorySet& set = SetFor(Parsed(DemoJson()));
  const std::string sha = study::TrajectorySetSha256(set);
  EXPECT_EQ(study::TrajectorySetSha256(set), sha);
  learner::Matrix features = set.features();
  features(3, 1) += 1e-12;
  EXPECT_NE(study::TrajectorySetSha256(
                learner::TrajectorySet::Create(features, set.feature_names(), set.ids()).value()),
            sha);
  std::vector<std::string> ids = set.ids();
  std::swap(ids[0], ids[1]);
  EXPECT_NE(study::TrajectorySetSha256(
                learner::TrajectorySet::Create(set.features(), set.feature_names(), ids).value()),
            sha);
}

class ProtocolEditTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = TempDir(::testing::UnitTest::GetInstance()->current_test_info()->name());
    db_ = dir_ + "/study.sqlite3";
    text_ = ProtocolServedFrom("demo_driver", dir_);
    UseLightSampler(text_);
    // In the file: earlier versions are served from their stored text, which TestServer's
    // options do not reach.
    text_["min_answer_ms"] = 0;
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // The protocol as the file `name` in the study's folder holds it.
  study::Protocol Version(const std::string& name) {
    std::ofstream(dir_ + "/" + name) << text_.dump();
    return study::LoadProtocol(dir_ + "/" + name).value();
  }
  static std::string Register(Api& api) {
    Reply r = api.Post("/api/studies/demo_driver/participants", json::object());
    EXPECT_EQ(r.status, 201) << r.body;
    return r.body["token"];
  }
  // Answers validly until `stop(step)` or the end; returns that step.
  static json Walk(Api& api, const study::Protocol& protocol, const std::string& token,
                   const std::function<bool(const json&)>& stop = nullptr) {
    json step = api.Get("/api/participants/" + token + "/step").body;
    while (step["kind"] != "complete" && !(stop && stop(step))) {
      Reply r = api.Post("/api/participants/" + token + "/steps/" + step["id"].get<std::string>(),
                         ValidAnswer(protocol, step));
      EXPECT_EQ(r.status, 200) << r.body;
      if (r.status != 200) break;
      step = r.body["next"];
    }
    return step;
  }
  static json SurveyFields(Api& api, const study::Protocol& protocol, const std::string& token) {
    return Walk(api, protocol, token,
                [](const json& s) { return s["kind"] == "survey"; })["survey"]["fields"];
  }

  std::string dir_, db_;
  json text_;
};

TEST_F(ProtocolEditTest, ParticipantsFinishOnTheirVersionAndTheExportSaysWhich) {
  const study::Protocol v1 = Version("v1.json");
  std::string early;
  {
    TestServer server(v1, db_, dir_);
    Api api(server.url());
    early = Register(api);
    // Consent given; the instructions of version 1 are on their screen.
    const json instructions =
        Walk(api, v1, early, [](const json& s) { return s["kind"] == "instructions"; });
    EXPECT_EQ(instructions["instructions"]["text"], v1.instructions);
  }
  // The edit mid-study: a typo fixed in the instructions, a new survey field.
  text_["instructions"] = v1.instructions + " (Typo fixed.)";
  text_["post_survey"].push_back(
      {{"id", "remarks"}, {"label", "Anything else?"}, {"type", "text"}, {"required", true}});
  const study::Protocol v2 = Version("v2.json");
  TestServer server(v2, db_, dir_);
  ASSERT_EQ(server.engine().context().protocol_version(), 2);
  Api api(server.url());
  const std::string late = Register(api);

  // The early participant keeps version 1 to the end; the late one has version 2.
  EXPECT_EQ(api.Get("/api/participants/" + early + "/step").body["instructions"]["text"],
            v1.instructions);
  EXPECT_EQ(api.Get("/api/participants/" + late + "/step").body["kind"], "consent");
  EXPECT_EQ(Walk(api, v2, late,
                 [](const json& s) { return s["kind"] == "instructions"; })["instructions"]["text"],
            v2.instructions);
  const json early_fields = SurveyFields(api, v1, early);
  const json late_fields = SurveyFields(api, v2, late);
  EXPECT_EQ(late_fields.size(), early_fields.size() + 1);
  EXPECT_EQ(late_fields.back()["id"], "remarks");
  EXPECT_EQ(Walk(api, v1, early)["kind"], "complete");
  EXPECT_EQ(Walk(api, v2, late)["kind"], "complete");

  // Every export table says which version served each row.
  auto db = store::Database::Open(db_).value();
  const auto tables = store::ExportAll(*db, "demo_driver", study::StoredStepKinds()).value();
  auto table_named = [&](const std::string& name) -> const store::Table& {
    return *std::find_if(tables.begin(), tables.end(),
                         [&](const store::Table& t) { return t.name == name; });
  };
  std::map<std::int64_t, std::int64_t> version_of;  // participant -> protocol_version
  for (const auto& row : table_named("participants").rows)
    version_of[std::get<std::int64_t>(row[0])] = std::get<std::int64_t>(row.back());
  EXPECT_EQ(version_of, (std::map<std::int64_t, std::int64_t>{{1, 1}, {2, 2}}));
  for (const store::Table& table : tables) {
    if (table.name == "study" || table.name == "protocol_versions") continue;
    ASSERT_EQ(table.columns.back(), "protocol_version") << table.name;
    for (const auto& row : table.rows)
      EXPECT_EQ(std::get<std::int64_t>(row.back()), version_of[std::get<std::int64_t>(row[0])])
          << table.name;
  }
  const store::Table& versions = table_named("protocol_versions");
  ASSERT_EQ(versions.rows.size(), 2u);
  EXPECT_EQ(std::get<std::string>(versions.rows[0][2]), study::Sha256Hex(v1.source_text));
  EXPECT_EQ(std::get<std::string>(versions.rows[1][2]), study::Sha256Hex(v2.source_text));
  EXPECT_EQ(std::get<std::string>(versions.rows[1][6]), v2.source_text);
  // The new version is in the audit log.
  int audited = 0;
  const auto audit = store::AccountStore(*db).Audit("demo_driver").value();
  for (const auto& row : audit) audited += row.action == "protocol_version";
  EXPECT_EQ(audited, 1);

  // The analysis pools versions whose learning is the same, and says so.
  const std::string out = dir_ + "/analysis";
  ASSERT_EQ(AnalyzeCommand({"--db", db_, "--protocol", dir_ + "/v2.json", "--out", out}), 0);
  json analysis = json::parse(std::ifstream(out + "/analysis.json"));
  EXPECT_EQ(analysis["participants"], 2);
  EXPECT_EQ(analysis["protocol_versions"], json::array({1, 2}));
  EXPECT_TRUE(analysis["pooled_difference"].is_null());
  // A file that was never served is refused.
  text_["instructions"] = "Never served.";
  Version("v9.json");
  EXPECT_EQ(AnalyzeCommand({"--db", db_, "--protocol", dir_ + "/v9.json", "--out", out}), 1);
}

TEST_F(ProtocolEditTest, VersionsWhoseLearningDiffersArePooledOnlyWhenAsked) {
  const study::Protocol v1 = Version("v1.json");
  {
    TestServer server(v1, db_, dir_);
    Api api(server.url());
    EXPECT_EQ(Walk(api, v1, Register(api))["kind"], "complete");
  }
  text_["blocks"][0]["queries"] = 4;
  const study::Protocol v2 = Version("v2.json");
  {
    TestServer server(v2, db_, dir_);
    Api api(server.url());
    EXPECT_EQ(Walk(api, v2, Register(api))["kind"], "complete");
  }
  const std::string out = dir_ + "/analysis";
  const std::string v2_file = dir_ + "/v2.json";
  EXPECT_EQ(AnalyzeCommand({"--db", db_, "--protocol", v2_file, "--out", out}), 1)
      << "versions 2 and 1 differ in block 'scale_information' (\"queries\": 4 vs 5)";
  EXPECT_FALSE(std::filesystem::exists(out + "/analysis.json"));
  ASSERT_EQ(
      AnalyzeCommand({"--db", db_, "--protocol", v2_file, "--out", out, "--protocol-version", "1"}),
      0);
  json analysis = json::parse(std::ifstream(out + "/analysis.json"));
  EXPECT_EQ(analysis["protocol_versions"], json::array({1}));
  EXPECT_EQ(analysis["participants"], 1);
  ASSERT_EQ(AnalyzeCommand({"--db", db_, "--protocol", v2_file, "--out", out, "--pool-versions"}),
            0);
  analysis = json::parse(std::ifstream(out + "/analysis.json"));
  EXPECT_EQ(analysis["protocol_versions"], json::array({1, 2}));
  EXPECT_EQ(analysis["participants"], 2);
  EXPECT_EQ(analysis["pooled_difference"],
            "versions 2 and 1 differ in block 'scale_information' (\"queries\": 4 vs 5)");
  EXPECT_EQ(
      AnalyzeCommand({"--db", db_, "--protocol", v2_file, "--out", out, "--protocol-version", "7"}),
      2);

  // Back to version 1's text: version 1 is current again, no third version.
  TestServer again(v1, db_, dir_);
  EXPECT_EQ(again.engine().context().protocol_version(), 1);
  auto db = store::Database::Open(db_).value();
  EXPECT_EQ(store::ExportProtocolVersions(*db, "demo_driver").value().rows.size(), 2u);
}

}  // namespace
}  // namespace scalestudy::testing
