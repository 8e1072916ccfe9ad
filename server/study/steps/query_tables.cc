#include "study/steps/query_tables.h"

#include "store/study_results.h"

namespace scalestudy::study {
namespace {

using store::Cell;
using store::StepColumnSource;
using store::StepTableColumn;
using store::ValueType;

template <typename Word>
store::ColumnDoc WordDoc(std::string description) {
  return {ValueType::kText, "", std::move(description), WordsOf<Word>()};
}

// Column `name` of QueriesTable, exported with the answers (StepColumnSource::kJoined).
StepTableColumn Joined(const std::string& name) {
  for (StepTableColumn column : QueriesTable().columns) {
    if (column.name != name) continue;
    column.source = StepColumnSource::kJoined;
    column.sql = name;
    return column;
  }
  return {name, {}, StepColumnSource::kJoined, name};  // not a column: the export says so
}

// The answers' export columns: first their query's (joined), then their own.
std::vector<StepTableColumn> AnswerColumns() {
  std::vector<StepTableColumn> columns = {Joined("block_position"),
                                          store::BlockIdColumn("query.block.id")};
  for (const char* name :
       {"role", "feedback", "epsilon", "algorithm", "query_index", "trajectory_a", "trajectory_b"})
    columns.push_back(Joined(name));
  const std::vector<StepTableColumn> own = {
      {"response",
       {ValueType::kNumber, "",
        "the answer psi in [-1, 1] on the epsilon grid; > 0 prefers A (soft choice: -1, 0, "
        "1)"},
       StepColumnSource::kStored,
       "value"},
      {"level",
       {ValueType::kInteger, "", "the answer's index on the slider's grid, from 0 (at -1)"}},
      {"rt_ms",
       {ValueType::kInteger, "ms",
        "the page's response time: query shown to answer sent, by the browser"}},
      {"slider_start", {ValueType::kNumber, "", "where the slider started (scale feedback)"}},
      {"moved",
       {ValueType::kBoolean,
        "",
        "1 when the participant moved the slider before answering",
        {"0", "1"}}},
      {"replays", {ValueType::kInteger, "", "how often the participant replayed the videos"}},
      {"meta",
       {ValueType::kJson, "", "every measurement the page sent with the answer"},
       StepColumnSource::kStored,
       "meta_json"},
      {"reloads",
       {ValueType::kInteger, "", "page reloads while the query was shown"},
       StepColumnSource::kStoredJsonNumber,
       "meta_json.reloads"},
      store::ShownAtColumn("the query"),
      store::AnsweredAtColumn("the answer"),
      store::ServerMsColumn(),
      {"posterior_mean_w",
       {ValueType::kJson, "",
        "E[w | D] after this answer (learning blocks): the reward weights, a unit vector"},
       StepColumnSource::kStored,
       "posterior_mean_w_json"},
      {"posterior_mean_alpha",
       {ValueType::kNumber, "",
        "E[alpha | D] after this answer: the participant's answer scale (section 3)"}},
      {"posterior_mean_sigma",
       {ValueType::kNumber, "", "E[sigma | D] after this answer, when sigma is learned"}},
      {"acceptance_rate",
       {ValueType::kNumber, "", "the posterior sampler's acceptance rate for this update"}},
      {"query_score",
       {ValueType::kNumber, "",
        "the chosen query's score: information gain in bits (eq. 13) or regret (eq. 14)"}}};
  columns.insert(columns.end(), own.begin(), own.end());
  return columns;
}

template <typename T>
Cell OptionalCell(const std::optional<T>& value) {
  if (!value) return std::monostate{};
  if constexpr (std::is_same_v<T, bool>)
    return std::int64_t{*value ? 1 : 0};
  else
    return *value;
}

// The wide table's column of an answer (exporting::WideTable): "<block>_q<query index>".
std::string AnswerColumnName(const std::vector<Cell>& keys) {
  const auto* block = std::get_if<std::string>(&keys[0]);
  const auto* index = std::get_if<std::int64_t>(&keys[1]);
  return (block ? *block : "") + "_q" + (index ? std::to_string(*index) : "");
}
store::ColumnDoc AnswerColumnDoc(const std::vector<Cell>& keys) {
  const auto* block = std::get_if<std::string>(&keys[0]);
  const auto* index = std::get_if<std::int64_t>(&keys[1]);
  return {ValueType::kNumber,
          "",
          "the answer to query " + (index ? std::to_string(*index) : "") + " (from 0) of block " +
              (block ? *block : "") + ", in [-1, 1]; > 0 prefers A",
          {}};
}

// The query of a row of `table`: QueriesTable's own columns, or AnswersTable's joined ones.
base::StatusOr<ServedQuery> QueryOfRow(const store::StepTable& table,
                                       const std::vector<Cell>& row) {
  const auto* position = store::IntegerCell(table, row, "block_position");
  const auto* index = store::IntegerCell(table, row, "query_index");
  const auto* role = store::TextCell(table, row, "role");
  const auto* feedback = store::TextCell(table, row, "feedback");
  const auto epsilon = store::NumberCell(table, row, "epsilon");
  const auto* algorithm = store::TextCell(table, row, "algorithm");
  const auto* a = store::TextCell(table, row, "trajectory_a");
  const auto* b = store::TextCell(table, row, "trajectory_b");
  if (!position || !index || !role || !feedback || !epsilon || !algorithm || !a || !b)
    return base::Status::Error("a stored query is incomplete");
  auto parsed_role = ParseBlockRole(*role);
  if (!parsed_role.ok()) return parsed_role.status();
  auto parsed_feedback = ParseFeedbackKind(*feedback);
  if (!parsed_feedback.ok()) return parsed_feedback.status();
  auto parsed_algorithm = ParseAlgorithm(*algorithm);
  if (!parsed_algorithm.ok()) return parsed_algorithm.status();
  return ServedQuery{BlockPosition(static_cast<int>(*position)),
                     QueryIndex(static_cast<int>(*index)),
                     *parsed_role,
                     *parsed_feedback,
                     *epsilon,
                     *parsed_algorithm,
                     *a,
                     *b,
                     store::NumberCell(table, row, "score").value_or(0.0)};
}

// A stored answer with its query, for the dashboard and the analysis.
base::Status FileAnsweredQuery(store::ParticipantResults& participant,
                               const std::vector<Cell>& row) {
  const store::StepTable& table = AnswersTable();
  auto query = QueryOfRow(table, row);
  if (!query.ok()) return query.status();
  const auto integer = [&](const char* column) { return store::IntegerCell(table, row, column); };
  const auto text = [&](const char* column) { return store::TextCell(table, row, column); };
  const auto* level = integer("level");
  const auto value = store::NumberCell(table, row, "value");
  if (!level || !value) return base::Status::Error("an answers row has no level or value");
  store::AnsweredQueryResult answer;
  answer.block_position = query->block_position.value();
  answer.query_index = query->query_index.value();
  answer.role = query->role;
  answer.feedback = query->feedback;
  answer.algorithm = query->algorithm;
  answer.trajectory_a = query->trajectory_a;
  answer.trajectory_b = query->trajectory_b;
  answer.level = static_cast<int>(*level);
  answer.value = *value;
  if (const auto* rt = integer("rt_ms")) answer.rt_ms = *rt;
  if (const auto* replays = integer("replays")) answer.replays = *replays;
  answer.slider_start = store::NumberCell(table, row, "slider_start");
  answer.score = store::NumberCell(table, row, "query_score");
  if (const auto* moved = integer("moved")) answer.moved = *moved != 0;
  if (const auto* shown = text("shown_at")) answer.shown_at = *shown;
  if (const auto* received = text("received_at")) answer.received_at = *received;
  participant.answers.push_back(std::move(answer));
  return base::Status::Ok();
}

}  // namespace

const store::StepTable& QueriesTable() {
  static const store::StepTable table = [] {
    store::StepTable t{
        "queries",
        "one row per query served",
        {store::BlockPositionColumn(),
         {"query_index", {ValueType::kInteger, "", "the query's index in its block, from 0"}},
         {"role", WordDoc<BlockRole>("what the block's answers are for")},
         {"feedback", WordDoc<FeedbackKind>("how the query was answered")},
         {"epsilon",
          {ValueType::kNumber, "",
           "the slider's step (1 for soft choice): the answer's bins are this wide"}},
         {"algorithm",
          WordDoc<Algorithm>("how the query was chosen: information gain (eq. 13), max regret "
                             "(eq. 14) or a random pair")},
         {"trajectory_a", {ValueType::kText, "", "the trajectory id shown as A"}},
         {"trajectory_b", {ValueType::kText, "", "the trajectory id shown as B"}},
         {"score",
          {ValueType::kNumber, "",
           "the query's score when it was chosen: information gain in bits (eq. 13) or regret "
           "(eq. 14)"}}}};
    t.received_at = false;  // written when served; the answer has the time
    t.exported = false;     // in the answers' export, joined
    return t;
  }();
  return table;
}

const store::StepTable& AnswersTable() {
  static const store::StepTable table = [] {
    store::StepTable t{"answers", "one row per answered query", AnswerColumns()};
    t.participant_counts = {{"answers", "answered queries", "", 0, "completed_at"}};
    t.file_results = FileAnsweredQuery;
    t.joined = &QueriesTable();
    t.export_first = true;
    t.progress_answers = true;
    t.ids = store::ParticipantIds::kAll;
    t.wide = {{{"block", "query_index"}, "response", AnswerColumnName, AnswerColumnDoc, true}};
    return t;
  }();
  return table;
}

std::vector<Cell> QueryCells(const ServedQuery& q) {
  return {std::int64_t{q.block_position.value()},
          std::int64_t{q.query_index.value()},
          std::string(ToString(q.role)),
          std::string(ToString(q.feedback)),
          q.epsilon,
          std::string(ToString(q.algorithm)),
          q.trajectory_a,
          q.trajectory_b,
          q.score};
}

std::vector<Cell> AnswerCells(const StoredAnswer& a) {
  return {a.value,
          std::int64_t{a.level},
          OptionalCell(a.rt_ms),
          OptionalCell(a.slider_start),
          OptionalCell(a.moved),
          OptionalCell(a.replays),
          a.meta_json,
          OptionalCell(a.posterior_mean_w_json),
          OptionalCell(a.posterior_mean_alpha),
          OptionalCell(a.posterior_mean_sigma),
          OptionalCell(a.acceptance_rate),
          a.query_score};
}

base::StatusOr<ServedQuery> LoadServedQuery(store::Database& db, std::int64_t step_id) {
  auto rows = store::LoadStepTableRows(db, QueriesTable(), step_id);
  if (!rows.ok()) return rows.status();
  if (rows->empty()) return base::Status::Error("no query for step " + std::to_string(step_id));
  auto query = QueryOfRow(QueriesTable(), rows->front());
  if (!query.ok())
    return base::Status::Error("step " + std::to_string(step_id) + ": " + query.status().message());
  return query;
}

base::StatusOr<std::vector<AnsweredLearningQuery>> LoadLearningAnswers(
    store::Database& db, std::int64_t participant_id) {
  auto rows = store::LoadParticipantStepRows(db, AnswersTable(), participant_id);
  if (!rows.ok()) return rows.status();
  struct Ordered {
    int position, index;
    AnsweredLearningQuery answer;
  };
  std::vector<Ordered> answers;
  const store::StepTable& table = AnswersTable();
  for (const std::vector<Cell>& row : *rows) {
    auto query = QueryOfRow(table, row);
    const auto* level = store::IntegerCell(table, row, "level");
    if (!query.ok() || !level)
      return base::Status::Error("an answered query of participant " +
                                 std::to_string(participant_id) + " is incomplete");
    if (query->role != BlockRole::kLearning) continue;
    answers.push_back({query->block_position.value(),
                       query->query_index.value(),
                       {query->block_position.value(), query->trajectory_a, query->trajectory_b,
                        static_cast<int>(*level)}});
  }
  std::stable_sort(answers.begin(), answers.end(), [](const Ordered& x, const Ordered& y) {
    return std::tie(x.position, x.index) < std::tie(y.position, y.index);
  });
  std::vector<AnsweredLearningQuery> out;
  for (Ordered& answer : answers) out.push_back(std::move(answer.answer));
  return out;
}

}  // namespace scalestudy::study
