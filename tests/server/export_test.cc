// Export round trips: the CSV files parse back (RFC 4180, by an independent reader here) to the
// database's rows and values, free text with commas, quotes and new lines included; partial
// participants are included and flagged; the wide table and JSON agree with the long table.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "bot/study_bot.h"
#include "cli/commands.h"
#include "export/codebook.h"
#include "export/table_formats.h"
#include "store/query_rows.h"
#include "store/step_table.h"
#include "store/study_export.h"
#include "study/admin_auth.h"
#include "study/steps/step_type.h"
#include "study/utc_time.h"
#include "test_server.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;

// RFC 4180 reader: quoted fields may hold commas, CR, LF and doubled quotes; records end in CRLF.
std::vector<std::vector<std::string>> ParseCsv(const std::string& text) {
  std::vector<std::vector<std::string>> records(1);
  std::string field;
  bool quoted = false, in_quotes = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_quotes) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        in_quotes = false;
      } else {
        field += c;
      }
    } else if (c == '"' && field.empty() && !quoted) {
      in_quotes = quoted = true;
    } else if (c == ',') {
      records.back().push_back(field);
      field.clear();
      quoted = false;
    } else if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') {
      records.back().push_back(field);
      field.clear();
      quoted = false;
      records.emplace_back();
      ++i;
    } else {
      field += c;
    }
  }
  if (records.back().empty()) records.pop_back();
  return records;
}

std::string Csv(const store::Table& table, bool bom = false) {
  std::ostringstream out;
  exporting::WriteCsv(table, out, bom);
  return out.str();
}

class ExportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = TempDir("export");
    db_ = dir_ + "/study.sqlite3";
    const study::Protocol protocol = WithLightSampler(ShippedProtocol("demo_driver"));
    TestServer server(protocol, db_, dir_);
    bot::BotOptions options{server.url(), protocol.study_id, 3, 2, 3};
    ASSERT_EQ(bot::RunBots(options, SetFor(protocol)).completed, 3);
    // A partial participant whose label has a comma, quotes and a new line.
    httplib::Client api(server.url());
    const json created = json::parse(api.Post("/api/studies/demo_driver/participants",
                                              json{{"label", kLabel}}.dump(), "application/json")
                                         ->body);
    const std::string token = created["token"];
    const json step = json::parse(api.Get("/api/participants/" + token + "/step")->body);
    ASSERT_EQ(api.Post("/api/participants/" + token + "/steps/" + step["id"].get<std::string>(),
                       R"({"response": {"consent": true}})", "application/json")
                  ->status,
              200);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  static constexpr char kLabel[] = "pilot, \"second\"\nline";
  std::string dir_, db_;
};

// The step kinds' tables (step_table.h) take their export_after places: the export's order is
// the one experimenters' scripts and the codebook have always had.
TEST_F(ExportTest, TheTablesKeepTheirOrderWithTheKindsTablesInTheirPlaces) {
  auto db = store::Database::Open(db_).value();
  const auto tables = store::ExportAll(*db, "demo_driver", study::StoredStepKinds()).value();
  std::vector<std::string> names;
  for (const store::Table& table : tables) names.push_back(table.name);
  EXPECT_EQ(names, (std::vector<std::string>{"answers", "participants", "ratings", "surveys",
                                             "quiz_attempts", "attention_checks", "client_events",
                                             "protocol_versions", "study", "practice_answers"}));
}

// A step table's description is checked before any SQL is made of it.
TEST_F(ExportTest, AStepTableWithABadDescriptionIsRefused) {
  auto db = store::Database::Open(db_).value();
  using store::StepColumnSource;
  const store::ColumnDoc doc{store::ValueType::kText, "", "x", {}};
  const store::StepTable injected{
      "surveys", "", {{"kind", doc, StepColumnSource::kStored, "kind; --"}}};
  const store::StepTable path{"surveys", "", {{"block", doc, StepColumnSource::kPayloadText, ""}}};
  const store::StepTable alone{
      "surveys", "", {{"field", doc, StepColumnSource::kJsonMemberName, "response_json"}}};
  for (const store::StepTable* table : {&injected, &path, &alone}) {
    auto exported = store::ExportStepTable(*db, *table, "demo_driver");
    ASSERT_FALSE(exported.ok());
    EXPECT_EQ(exported.status().code(), base::StatusCode::kInvalidArgument)
        << exported.status().message();
  }
  EXPECT_FALSE(store::InsertStepTableRow(*db, injected, 1, {std::string("form")}).ok());
}

// A table that joins another of its kind (an answer its query) exports the joined columns beside
// its own, only for its rows, with every recruiter id when it asks; the joined table is not
// exported on its own, the joining one goes first, and its count sits where it says.
TEST_F(ExportTest, AJoinedTableIsExportedThroughTheTableThatJoinsIt) {
  auto db = store::Database::Open(db_).value();
  ASSERT_TRUE(db->Run("CREATE TABLE test_served (step_id INTEGER PRIMARY KEY, pair TEXT)").ok());
  ASSERT_TRUE(db->Run("CREATE TABLE test_picks (step_id INTEGER PRIMARY KEY, pick INTEGER, "
                      "meta_json TEXT, received_at TEXT NOT NULL DEFAULT 'now')")
                  .ok());
  using store::StepColumnSource;
  const store::ColumnDoc doc{store::ValueType::kText, "", "x", {}};
  store::StepTable served{"test_served", "one row per pair served", {{"pair", doc}}};
  served.received_at = false;
  served.exported = false;
  store::StepTable picks{
      "test_picks",
      "one row per pick",
      {{"pair", doc, StepColumnSource::kJoined, "pair"},
       {"pick", doc},
       {"reloads", doc, StepColumnSource::kStoredJsonNumber, "meta_json.reloads"}}};
  picks.columns.push_back({"meta", doc, StepColumnSource::kStored, "meta_json"});
  picks.joined = &served;
  picks.export_first = true;
  picks.ids = store::ParticipantIds::kAll;
  picks.participant_counts = {{"picks", "picks", "", 0, "completed_at"}};
  const std::int64_t first = store::QueryInt(db->Query("SELECT MIN(id) FROM steps")).value();
  const std::int64_t participant =
      store::QueryInt(db->Query("SELECT participant_id FROM steps WHERE id = ?", first)).value();
  ASSERT_TRUE(store::InsertStepTableRow(*db, served, first, {std::string("a|b")}).ok());
  ASSERT_TRUE(store::InsertStepTableRow(*db, served, first + 1, {std::string("c|d")}).ok());
  ASSERT_TRUE(store::InsertStepTableRow(*db, picks, first,
                                        {std::int64_t{1}, std::string(R"({"reloads":2})")})
                  .ok());

  const store::Table exported = store::ExportStepTable(*db, picks, "demo_driver").value();
  ASSERT_EQ(exported.rows.size(), 1u);  // the pair served but not picked is not a row
  const auto cell = [&](const char* name) {
    const auto at = std::find(exported.columns.begin(), exported.columns.end(), name);
    EXPECT_NE(at, exported.columns.end()) << name;
    return exported.rows[0][static_cast<size_t>(at - exported.columns.begin())];
  };
  EXPECT_EQ(cell("pair"), store::Cell(std::string("a|b")));
  EXPECT_EQ(cell("reloads"), store::Cell(std::int64_t{2}));
  EXPECT_EQ(cell("participant"), store::Cell(participant));
  EXPECT_EQ(exported.columns[1], "study");  // every id, as the answers have them
  EXPECT_EQ(exported.columns[9], "completed");

  const store::StepKinds kinds{{}, {&served, &picks}, {}};
  const std::vector<std::string> names = store::ExportTableNames(kinds);
  EXPECT_EQ(names.front(), "test_picks");
  EXPECT_EQ(std::count(names.begin(), names.end(), "test_served"), 0);
  const store::Table participants = store::ExportParticipants(*db, "demo_driver", kinds).value();
  const auto completed_at =
      std::find(participants.columns.begin(), participants.columns.end(), "completed_at");
  ASSERT_NE(completed_at + 1, participants.columns.end());
  EXPECT_EQ(*(completed_at + 1), "picks");

  // The read model's rows: the table's columns, the joined one's, the step's and the row's times.
  const auto rows = store::LoadParticipantStepRows(*db, picks, participant).value();
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(store::ResultColumns(picks),
            (std::vector<std::string>{"pick", "meta_json", "pair", "shown_at", "received_at"}));
  ASSERT_NE(store::TextCell(picks, rows[0], "pair"), nullptr);
  EXPECT_EQ(*store::TextCell(picks, rows[0], "pair"), "a|b");
  EXPECT_EQ(*store::TextCell(picks, rows[0], "received_at"), "now");

  // A member without its column, and a joined column without a join, are refused.
  store::StepTable no_member = picks;
  no_member.columns = {{"reloads", doc, StepColumnSource::kStoredJsonNumber, "meta_json"}};
  store::StepTable no_join = picks;
  no_join.joined = nullptr;
  for (const store::StepTable* table : {&no_member, &no_join}) {
    auto refused = store::ExportStepTable(*db, *table, "demo_driver");
    ASSERT_FALSE(refused.ok());
    EXPECT_EQ(refused.status().code(), base::StatusCode::kInvalidArgument);
  }
}

// A table of several rows per step (rows_by) gives them back and exports them in that order,
// whatever order they were stored in, and keeps its kUnexported columns out of the export (the
// quiz's attempts and their requests' hashes).
TEST_F(ExportTest, AStepTableOfSeveralRowsPerStepKeepsTheirOrderAndItsUnexportedColumn) {
  auto db = store::Database::Open(db_).value();
  const store::Table quiz =
      store::ExportStepTable(*db, *study::StepTypeFor(study::StepKind("quiz")).table(),
                             "demo_driver")
          .value();
  EXPECT_EQ(std::count(quiz.columns.begin(), quiz.columns.end(), "request_sha256"), 0);
  EXPECT_EQ(quiz.rows.size(), static_cast<size_t>(CountRows(db_, "quiz_attempts")));

  // No index orders this table's rows: only rows_by does.
  ASSERT_TRUE(db->Run("CREATE TABLE test_tries (id INTEGER PRIMARY KEY, step_id INTEGER NOT "
                      "NULL, n INTEGER NOT NULL, sha TEXT NOT NULL, received_at TEXT NOT NULL "
                      "DEFAULT 'now')")
                  .ok());
  using store::StepColumnSource;
  const store::StepTable tries{
      "test_tries",
      "one row per try",
      {{"n", {store::ValueType::kInteger, "", "the try's number"}},
       {"sha", {store::ValueType::kText, "", "its hash"}, StepColumnSource::kUnexported}},
      "",
      "n"};
  const std::int64_t step_id = store::QueryInt(db->Query("SELECT MIN(id) FROM steps")).value();
  for (std::int64_t n : {2, 3, 1})
    ASSERT_TRUE(
        store::InsertStepTableRow(*db, tries, step_id, {n, "sha-" + std::to_string(n)}).ok());
  const auto rows = store::LoadStepTableRows(*db, tries, step_id).value();
  ASSERT_EQ(rows.size(), 3u);
  for (std::int64_t n = 1; n <= 3; ++n) {
    EXPECT_EQ(rows[n - 1][0], store::Cell(n));
    EXPECT_EQ(rows[n - 1][1], store::Cell("sha-" + std::to_string(n)));
  }
  const store::Table exported = store::ExportStepTable(*db, tries, "demo_driver").value();
  EXPECT_EQ(std::count(exported.columns.begin(), exported.columns.end(), "sha"), 0);
  const size_t n = static_cast<size_t>(
      std::find(exported.columns.begin(), exported.columns.end(), "n") - exported.columns.begin());
  ASSERT_EQ(exported.rows.size(), 3u);
  for (std::int64_t r = 0; r < 3; ++r)
    EXPECT_EQ(exported.rows[static_cast<size_t>(r)][n], store::Cell(r + 1));

  EXPECT_TRUE(store::IsPlainSqlName("request_sha256"));
  EXPECT_FALSE(store::IsPlainSqlName("2nd"));
  EXPECT_FALSE(store::IsPlainSqlName("rating.block.id"));
  EXPECT_TRUE(store::IsPlainSqlName("rating.block.id", /*dotted=*/true));
}

TEST_F(ExportTest, CsvRoundTripsTheDatabase) {
  auto db = store::Database::Open(db_).value();
  const auto tables = store::ExportAll(*db, "demo_driver", study::StoredStepKinds()).value();
  const store::Table& answers = tables[0];
  const store::Table& participants = tables[1];

  const auto rows = ParseCsv(Csv(answers));
  ASSERT_EQ(rows.size(), 1 + static_cast<size_t>(CountRows(db_, "answers")));
  EXPECT_EQ(rows[0], answers.columns);
  EXPECT_EQ(rows.size(), 1u + 3 * 15);
  // Every answer's value and level as stored, row by row.
  auto stored = db->Prepare(
                      "SELECT a.value, a.level, q.trajectory_a FROM answers a JOIN queries q "
                      "ON q.step_id = a.step_id JOIN steps s ON s.id = a.step_id ORDER BY "
                      "s.participant_id, s.step_index")
                    .value();
  const auto column = [&](const std::string& name) {
    return std::find(answers.columns.begin(), answers.columns.end(), name) -
           answers.columns.begin();
  };
  for (size_t r = 1; r < rows.size(); ++r) {
    ASSERT_TRUE(stored.Step().value());
    EXPECT_EQ(std::stod(rows[r][column("response")]), stored.ColumnDouble(0));
    EXPECT_EQ(rows[r][column("level")], std::to_string(stored.ColumnInt(1)));
    EXPECT_EQ(rows[r][column("trajectory_a")], stored.ColumnText(2));
    EXPECT_EQ(rows[r].size(), answers.columns.size());
    EXPECT_EQ(json::parse(rows[r][column("meta")])["client"], "scalestudy-bot");
  }
  // Participants: the partial one is there, flagged, with its label intact.
  const auto people = ParseCsv(Csv(participants));
  ASSERT_EQ(people.size(), 1u + 4);
  const auto label = std::find(people[0].begin(), people[0].end(), "label") - people[0].begin();
  const auto completed =
      std::find(people[0].begin(), people[0].end(), "completed") - people[0].begin();
  EXPECT_EQ(people[4][label], kLabel);
  EXPECT_EQ(people[4][completed], "0");
  EXPECT_EQ(people[1][completed], "1");
  // The post-survey's free text survives, one row per field (its "comments" here).
  const auto surveys = ParseCsv(Csv(tables[3]));
  ASSERT_EQ(surveys.size(), 1u + 3);
  const auto field = std::find(surveys[0].begin(), surveys[0].end(), "field") - surveys[0].begin();
  const auto value = std::find(surveys[0].begin(), surveys[0].end(), "value") - surveys[0].begin();
  EXPECT_EQ(surveys[1][static_cast<size_t>(field)], "comments");
  EXPECT_EQ(surveys[1][static_cast<size_t>(value)],
            "bot answer, with a comma, a \"quote\"\nand a new line");
  EXPECT_EQ(ParseCsv(Csv(tables[4])).size(),
            1u + static_cast<size_t>(CountRows(db_, "quiz_attempts")));
  EXPECT_EQ(ParseCsv(Csv(tables[2])).size(), 1u + 3 * 2);  // two ratings each
  // Excel's byte-order mark on request only.
  EXPECT_EQ(Csv(tables[2], true).substr(0, 3), "\xEF\xBB\xBF");
  EXPECT_NE(Csv(tables[2]).substr(0, 3), "\xEF\xBB\xBF");
}

// The times in participants.csv and answers.csv, against the stored timestamps read here in C++:
// registration to completion, each block's first question shown to its last answered, and each
// answer's arrival after its query was served.
TEST_F(ExportTest, TimesAreTheServersClock) {
  auto db = store::Database::Open(db_).value();
  const auto tables = store::ExportAll(*db, "demo_driver", study::StoredStepKinds()).value();
  auto seconds = [](const std::string& from, const std::string& to) {
    return std::chrono::duration<double>(study::ParseUtcTimestamp(to).value() -
                                         study::ParseUtcTimestamp(from).value())
        .count();
  };
  auto cell = [](const store::Table& t, size_t row, const std::string& column) {
    const auto at = std::find(t.columns.begin(), t.columns.end(), column);
    EXPECT_NE(at, t.columns.end()) << column;
    return t.rows[row][static_cast<size_t>(at - t.columns.begin())];
  };
  const store::Table& participants = tables[1];
  ASSERT_EQ(participants.rows.size(), 4u);
  for (size_t r = 0; r < participants.rows.size(); ++r) {
    const std::int64_t id = std::get<std::int64_t>(cell(participants, r, "participant"));
    auto p = db->Prepare("SELECT created_at, completed_at FROM participants WHERE id = ?").value();
    ASSERT_TRUE(p.Bind(1, id).ok());
    ASSERT_TRUE(p.Step().value());
    if (r == 3) {  // the partial participant
      EXPECT_TRUE(
          std::holds_alternative<std::monostate>(cell(participants, r, "seconds_to_complete")));
      EXPECT_TRUE(std::holds_alternative<std::monostate>(cell(participants, r, "block_seconds")));
      continue;
    }
    EXPECT_NEAR(std::get<double>(cell(participants, r, "seconds_to_complete")),
                seconds(p.ColumnText(0), p.ColumnText(1)), 0.051);
    // Per block position: its first question shown and its last answered.
    std::map<std::int64_t, std::pair<std::string, std::string>> spans;
    auto b =
        db->Prepare(
              "SELECT block_position, shown_at, answered_at FROM steps WHERE participant_id = ? "
              "AND kind IN ('query', 'attention_check') ORDER BY step_index")
            .value();
    ASSERT_TRUE(b.Bind(1, id).ok());
    while (b.Step().value()) {
      auto [span, fresh] = spans.try_emplace(b.ColumnInt(0), b.ColumnText(1), b.ColumnText(2));
      if (!fresh) span->second.second = b.ColumnText(2);
    }
    ASSERT_EQ(spans.size(), 3u);
    std::istringstream exported(std::get<std::string>(cell(participants, r, "block_seconds")));
    for (const auto& [position, span] : spans) {
      double v = -1;
      ASSERT_TRUE(exported >> v) << "block " << position;
      EXPECT_NEAR(v, seconds(span.first, span.second), 0.051) << "block " << position;
    }
  }
  const store::Table& answers = tables[0];
  for (size_t r = 0; r < answers.rows.size(); ++r) {
    const double expected = seconds(std::get<std::string>(cell(answers, r, "shown_at")),
                                    std::get<std::string>(cell(answers, r, "answered_at"))) *
                            1000;
    EXPECT_NEAR(static_cast<double>(std::get<std::int64_t>(cell(answers, r, "server_ms"))),
                expected, 1.0);
  }
}

TEST_F(ExportTest, WideTableAndJsonAgreeWithTheLongTable) {
  auto db = store::Database::Open(db_).value();
  const auto tables = store::ExportAll(*db, "demo_driver", study::StoredStepKinds()).value();
  ASSERT_EQ(tables[3].name, "surveys");
  std::vector<store::Table> with_wide = tables;
  exporting::InsertWideTable(with_wide, study::StoredStepKinds());
  ASSERT_EQ(with_wide[2].name, "participants_wide");
  const store::Table wide = with_wide[2];
  ASSERT_EQ(wide.rows.size(), 4u);
  // 15 query columns and 2 rating columns, named by block id, and one per survey field.
  for (const char* c : {"scale_information_q0", "soft_information_q4", "validation_q2",
                        "scale_information_rating", "soft_information_rating"})
    EXPECT_NE(std::find(wide.columns.begin(), wide.columns.end(), c), wide.columns.end()) << c;
  std::set<std::string> fields;
  const auto kind = std::find(tables[3].columns.begin(), tables[3].columns.end(), "kind") -
                    tables[3].columns.begin();
  const auto field = std::find(tables[3].columns.begin(), tables[3].columns.end(), "field") -
                     tables[3].columns.begin();
  for (const auto& row : tables[3].rows)
    fields.insert(exporting::CellText(row[kind]) + "_" + exporting::CellText(row[field]));
  EXPECT_GE(fields.size(), 1u);
  EXPECT_EQ(wide.columns.size(), tables[1].columns.size() + 17 + fields.size());
  for (const std::string& f : fields)
    EXPECT_NE(std::find(wide.columns.begin(), wide.columns.end(), f), wide.columns.end()) << f;
  const json all = exporting::TablesJson(tables);
  ASSERT_EQ(all["answers"].size(), 45u);
  const json& first = all["answers"][0];
  EXPECT_TRUE(first["meta"].is_object());
  // A learning answer carries the posterior mean after it (d numbers), a validation answer none.
  int learning = 0, validation = 0;
  for (const json& answer : all["answers"]) {
    if (answer["role"] == "learning") {
      ++learning;
      ASSERT_TRUE(answer["posterior_mean_w"].is_array()) << answer.dump();
      EXPECT_EQ(answer["posterior_mean_w"].size(), 10u);
      for (const json& w : answer["posterior_mean_w"]) EXPECT_TRUE(w.is_number());
    } else {
      ++validation;
      EXPECT_EQ(answer["role"], "validation");
      EXPECT_TRUE(answer["posterior_mean_w"].is_null()) << answer.dump();
    }
  }
  EXPECT_EQ(learning, 3 * 10);
  EXPECT_EQ(validation, 3 * 5);
  // The wide cell of the first answer is its long-table response.
  const auto column = std::find(wide.columns.begin(), wide.columns.end(),
                                first["block"].get<std::string>() + "_q" +
                                    std::to_string(first["query_index"].get<int>())) -
                      wide.columns.begin();
  const auto answer_response =
      std::find(tables[0].columns.begin(), tables[0].columns.end(), "response") -
      tables[0].columns.begin();
  EXPECT_EQ(exporting::CellText(wide.rows[0][column]),
            exporting::CellText(tables[0].rows[0][answer_response]));
}

// The codebook and the Psych-DS data dictionary describe exactly the columns exported, every one
// with a description; surveys.csv is long (one row per answered field), and participants_wide
// has each field's answer.
TEST_F(ExportTest, TheCodebookDescribesEveryExportedColumnAndNothingElse) {
  auto db = store::Database::Open(db_).value();
  std::vector<store::Table> tables =
      store::ExportAll(*db, "demo_driver", study::StoredStepKinds()).value();
  exporting::InsertWideTable(tables, study::StoredStepKinds());
  const json description = exporting::DatasetDescription(tables);
  EXPECT_EQ(description["@type"], "Dataset");
  std::vector<std::string> described, exported;
  for (const json& v : description["variableMeasured"]) {
    described.push_back(v["propertyID"]);
    EXPECT_FALSE(v["description"].get<std::string>().ends_with(": ")) << v.dump();
  }
  const std::string codebook = exporting::CodebookMarkdown(
      tables, [](const std::string& t) { return t + ".csv"; }, study::StoredStepKinds());
  for (const store::Table& table : tables) {
    ASSERT_EQ(table.docs.size(), table.columns.size()) << table.name;
    EXPECT_NE(codebook.find("## " + table.name + ".csv\n\n" + table.description), std::string::npos)
        << table.name;
    for (size_t c = 0; c < table.columns.size(); ++c) {
      exported.push_back(table.name + "." + table.columns[c]);
      EXPECT_FALSE(table.docs[c].description.empty()) << exported.back();
      EXPECT_NE(codebook.find("| " + table.columns[c] + " | " +
                              std::string(store::ToString(table.docs[c].type)) + " |"),
                std::string::npos)
          << exported.back();
    }
  }
  EXPECT_EQ(described, exported);
  // The vocabulary's words are the allowed values, and the survey's questions are listed.
  EXPECT_NE(codebook.find("| status | text |  | started, in_progress, completed, withdrawn"),
            std::string::npos);
  EXPECT_NE(codebook.find("## Survey fields"), std::string::npos);
  // The tables' names and order are known without reading the database (the dashboard's list).
  std::vector<std::string> names;
  for (const store::Table& table : tables) names.push_back(table.name);
  std::vector<std::string> expected = store::ExportTableNames(study::StoredStepKinds());
  exporting::InsertWideTableName(expected, study::StoredStepKinds());
  EXPECT_EQ(names, expected);
  // A step's kind is an open word: its allowed values are the registered kinds' words.
  const auto events = std::find_if(tables.begin(), tables.end(),
                                   [](const store::Table& t) { return t.name == "client_events"; });
  ASSERT_NE(events, tables.end());
  const size_t step_kind =
      static_cast<size_t>(std::find(events->columns.begin(), events->columns.end(), "step_kind") -
                          events->columns.begin());
  ASSERT_LT(step_kind, events->columns.size());
  EXPECT_EQ(events->docs[step_kind].levels, study::StoredStepKinds().words);
  EXPECT_EQ(events->docs[step_kind].levels.size(), study::StepTypes().size());
  // surveys.csv: one row per answered field, each with its value.
  const store::Table& surveys = tables[4];
  ASSERT_EQ(surveys.name, "surveys");
  const auto column = [&](const std::string& name) {
    return std::find(surveys.columns.begin(), surveys.columns.end(), name) -
           surveys.columns.begin();
  };
  auto stored = db->Prepare(
                      "SELECT v.response_json FROM surveys v JOIN steps s ON s.id = v.step_id "
                      "JOIN participants p ON p.id = s.participant_id WHERE p.study_id = ?")
                    .value();
  ASSERT_TRUE(stored.Bind(1, std::string("demo_driver")).ok());
  size_t fields = 0;
  while (stored.Step().value()) fields += json::parse(stored.ColumnText(0)).size();
  EXPECT_GT(fields, 0u);
  EXPECT_EQ(surveys.rows.size(), fields);
  for (const auto& row : surveys.rows)
    EXPECT_FALSE(std::holds_alternative<std::monostate>(row[column("field")]));
  // Through `scalestudy export`: both files beside the data.
  const std::string out = dir_ + "/codebook";
  ASSERT_EQ(ExportCommand({"--db", db_, "--out", out}), 0);
  std::string dictionary;
  for (const auto& entry : std::filesystem::directory_iterator(out))
    if (entry.path().string().ends_with("_dataset_description.json"))
      dictionary = entry.path().string();
  ASSERT_FALSE(dictionary.empty());
  EXPECT_TRUE(
      std::filesystem::exists(dictionary.substr(0, dictionary.size() - 24) + "codebook.md"));
  std::ifstream in(dictionary);
  EXPECT_EQ(json::parse(in), description);
}

// Formula injection (OWASP): in every table, a text cell beginning with '=', '+', '-', '@', a tab
// or a carriage return is written with a leading "'", numbers never are, and the JSON export keeps
// the text as it is.
TEST_F(ExportTest, TextThatSpreadsheetsWouldEvaluateIsNeutralisedInCsvOnly) {
  auto db = store::Database::Open(db_).value();
  std::vector<store::Table> tables =
      store::ExportAll(*db, "demo_driver", study::StoredStepKinds()).value();
  exporting::InsertWideTable(tables, study::StoredStepKinds());
  int numbers = 0, negative_numbers = 0;
  for (char first : {'=', '+', '-', '@', '\t', '\r'}) {
    for (store::Table table : tables) {
      // A table without rows (client_events here) gets one row of text in every column.
      if (table.rows.empty())
        table.rows.push_back(std::vector<store::Cell>(table.columns.size(), ""));
      const std::string text = std::string(1, first) + "HYPERLINK(\"https://x.test\")";
      std::vector<std::vector<bool>> is_text;
      for (auto& row : table.rows) {
        is_text.emplace_back();
        for (auto& cell : row) {
          is_text.back().push_back(std::holds_alternative<std::string>(cell));
          if (is_text.back().back()) cell = text;
        }
      }
      const auto parsed = ParseCsv(Csv(table));
      ASSERT_EQ(parsed.size(), table.rows.size() + 1) << table.name;
      const json as_json = exporting::TablesJson({table})[table.name];
      for (size_t r = 0; r < table.rows.size(); ++r) {
        for (size_t c = 0; c < table.columns.size(); ++c) {
          const store::Cell& cell = table.rows[r][c];
          if (is_text[r][c]) {
            EXPECT_EQ(parsed[r + 1][c], "'" + text) << table.name << "." << table.columns[c];
            EXPECT_EQ(as_json[r][table.columns[c]], text) << table.name << "." << table.columns[c];
          } else {
            EXPECT_EQ(parsed[r + 1][c], exporting::CellText(cell))
                << table.name << "." << table.columns[c];
            numbers += !std::holds_alternative<std::monostate>(cell);
            negative_numbers += std::holds_alternative<double>(cell) && std::get<double>(cell) < 0;
          }
        }
      }
    }
  }
  EXPECT_GT(numbers, 0);
  EXPECT_GT(negative_numbers, 0) << "no negative number was checked";
  // Through `scalestudy export`, as an experimenter gets it.
  ASSERT_TRUE(db->Run("UPDATE participants SET label = '=1+1' WHERE label = ?", kLabel).ok());
  const std::string out = dir_ + "/neutralised";
  ASSERT_EQ(ExportCommand({"--db", db_, "--out", out}), 0);
  ASSERT_EQ(ExportCommand({"--db", db_, "--out", out, "--format", "json"}), 0);
  std::string csv, all;
  for (const auto& entry : std::filesystem::directory_iterator(out)) {
    std::stringstream text;
    text << std::ifstream(entry.path()).rdbuf();
    if (entry.path().string().ends_with("_participants.csv")) csv = text.str();
    if (entry.path().string().ends_with("_all.json")) all = text.str();
  }
  const auto people = ParseCsv(csv);
  const auto label = std::find(people[0].begin(), people[0].end(), "label") - people[0].begin();
  EXPECT_EQ(people[4][label], "'=1+1");
  EXPECT_EQ(json::parse(all)["participants"][3]["label"], "=1+1");
}

// Two studies served in turn on one database file export apart: through the store, the
// dashboard's download and `scalestudy export`, which needs --study once the file holds two.
TEST_F(ExportTest, TwoStudiesOnOneDatabaseExportApart) {
  study::Protocol second = WithLightSampler(ShippedProtocol("demo_driver"));
  second.study_id = "second_study";
  const std::string token = "0123456789abcdef-export-admin";
  auto admin = study::AdminAuth::Open(db_, token, nullptr).value();
  {
    TestServer server(second, db_, dir_, {.admin = admin.get()});
    httplib::Client api(server.url());
    for (int i = 0; i < 2; ++i)
      ASSERT_EQ(
          api.Post("/api/studies/second_study/participants", "{}", "application/json")->status,
          201);
    const auto download = api.Get("/api/admin/studies/second_study/export.json",
                                  {{"Authorization", "Bearer " + token}});
    ASSERT_EQ(download->status, 200) << download->body;
    const json all = json::parse(download->body);
    ASSERT_EQ(all["participants"].size(), 2u) << "the download holds another study's participants";
    for (const json& row : all["participants"]) EXPECT_EQ(row["study"], "second_study");
    EXPECT_TRUE(all["answers"].empty());
  }
  auto db = store::Database::Open(db_).value();
  EXPECT_EQ(store::StudyIds(*db).value(),
            (std::vector<std::string>{"demo_driver", "second_study"}));
  for (const auto& [study, participants] :
       std::vector<std::pair<std::string, size_t>>{{"demo_driver", 4}, {"second_study", 2}}) {
    const auto tables = store::ExportAll(*db, study, study::StoredStepKinds()).value();
    EXPECT_EQ(tables[1].rows.size(), participants) << study;
    // Every row of every table is of a participant of that study.
    std::set<std::int64_t> ids;
    for (const auto& row : tables[1].rows) ids.insert(std::get<std::int64_t>(row[0]));
    for (const store::Table& table : tables) {
      if (table.name == "study" || table.name == "protocol_versions") {
        for (const auto& row : table.rows) EXPECT_EQ(std::get<std::string>(row[0]), study);
        continue;
      }
      for (const auto& row : table.rows)
        EXPECT_TRUE(ids.count(std::get<std::int64_t>(row[0]))) << study << ": " << table.name;
    }
    const auto study_table = std::find_if(tables.begin(), tables.end(),
                                          [](const store::Table& t) { return t.name == "study"; });
    ASSERT_NE(study_table, tables.end());
    const store::Table& study_row = *study_table;
    ASSERT_EQ(study_row.rows.size(), 1u);
    EXPECT_EQ(std::get<std::string>(study_row.rows[0][0]), study);
    EXPECT_EQ(std::get<std::string>(study_row.rows[0][3]), "zscore");  // the demo's
  }
  const std::string out = dir_ + "/two_studies";
  EXPECT_EQ(ExportCommand({"--db", db_, "--out", out}), 2) << "which study, with two?";
  EXPECT_EQ(ExportCommand({"--db", db_, "--out", out, "--study", "third"}), 1);
  ASSERT_EQ(
      ExportCommand({"--db", db_, "--out", out, "--study", "second_study", "--format", "json"}), 0);
  // Its data, codebook and data dictionary, all named for it.
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(out)) {
    EXPECT_TRUE(entry.path().filename().string().starts_with("second_study_")) << entry.path();
    if (entry.path().string().ends_with("_all.json")) files.push_back(entry.path());
  }
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(out), {}), 3);
  ASSERT_EQ(files.size(), 1u);
  const auto file = files[0];
  EXPECT_TRUE(file.filename().string().starts_with("second_study_")) << file;
  EXPECT_EQ(json::parse(std::ifstream(file))["participants"].size(), 2u);
}

TEST_F(ExportTest, CommandWritesDatedFiles) {
  const std::string out = dir_ + "/out";
  ASSERT_EQ(ExportCommand({"--db", db_, "--out", out, "--bom"}), 0);
  ASSERT_EQ(ExportCommand({"--db", db_, "--out", out, "--format", "json"}), 0);
  std::set<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(out))
    names.insert(entry.path().filename().string().substr(23));  // after demo_driver_YYYY-MM-DD_
  EXPECT_EQ(names, (std::set<std::string>{
                       "all.json", "answers.csv", "attention_checks.csv", "client_events.csv",
                       "codebook.md", "dataset_description.json", "participants.csv",
                       "participants_wide.csv", "practice_answers.csv", "protocol_versions.csv",
                       "study.csv", "quiz_attempts.csv", "ratings.csv", "surveys.csv"}));
  EXPECT_EQ(ExportCommand({"--db", dir_ + "/missing.sqlite3", "--out", out}), 1);
  EXPECT_EQ(ExportCommand({"--db", db_, "--out", out, "--format", "xml"}), 2);
}

}  // namespace
}  // namespace scalestudy::testing
