// The two dialects' migrations (migrations/*.sql, migrations/postgresql/*.sql) build the same
// schema: every table with the same columns (name, type class, not null, default, primary key),
// the same unique constraints and indexes (columns, partial or not), the same foreign keys (with
// their ON DELETE) and the same CHECK constraints (compared by the identifiers and literals they
// mention). Read back from each database's own catalogue, not from the SQL files.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "store/database.h"
#include "store/migrations.h"
#include "test_databases.h"

namespace scalestudy::store {
namespace {

using testing::Backend;
using testing::TestDatabase;

struct Column {
  std::string type;  // integer, real, text
  bool not_null = false;
  std::string default_value;  // normalised: "now", a literal, or ""
  auto operator<=>(const Column&) const = default;
};

struct TableShape {
  std::map<std::string, Column> columns;
  std::vector<std::string> primary_key;
  std::set<std::string> indexes;       // "unique|partial|col1,col2" (primary key excluded)
  std::set<std::string> foreign_keys;  // "column->table.column on delete ACTION"
  std::set<std::string> checks;        // the sorted words of each CHECK
  auto operator<=>(const TableShape&) const = default;
};
using Schema = std::map<std::string, TableShape>;

std::string Lower(std::string text) {
  for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return text;
}

std::string TypeClass(const std::string& declared) {
  const std::string t = Lower(declared);
  if (t.find("int") != std::string::npos) return "integer";
  if (t.find("real") != std::string::npos || t.find("double") != std::string::npos) return "real";
  if (t.find("text") != std::string::npos) return "text";
  return "other: " + t;
}

// A default as both dialects spell it: the current time as "now", literals without casts.
std::string NormalDefault(std::string value) {
  value = Lower(value);
  if (value.find("strftime") != std::string::npos ||
      value.find("scalestudy_now") != std::string::npos ||
      value.find("clock_timestamp") != std::string::npos)
    return "now";
  for (const char* cast : {"::text", "::bigint", "::integer"}) {
    for (size_t at = value.find(cast); at != std::string::npos; at = value.find(cast))
      value.erase(at, std::string(cast).size());
  }
  std::erase_if(value, [](char c) { return c == '(' || c == ')' || c == ' '; });
  return value;
}

// The identifiers and literals of a CHECK, without SQL's keywords, casts and operators: "status
// IN ('a', 'b')" and "((status = ANY (ARRAY['a'::text, 'b'::text])))" both give {'a', 'b',
// status}.
std::string CheckWords(const std::string& text) {
  static const std::set<std::string> kIgnored = {"check",   "in",  "any",     "array", "and",
                                                 "or",      "not", "between", "text",  "bigint",
                                                 "integer", "is",  "null"};
  std::set<std::string> words;
  std::string word;
  bool quoted = false;
  auto flush = [&] {
    if (!word.empty() && !kIgnored.count(Lower(word)))
      words.insert(word[0] == '\'' ? word : Lower(word));
    word.clear();
  };
  for (char c : text) {
    if (quoted) {
      word += c;
      if (c == '\'') {
        quoted = false;
        flush();
      }
    } else if (c == '\'') {
      flush();
      word = "'";
      quoted = true;
    } else if (std::isalnum(static_cast<unsigned char>(c)) || c == '_') {
      word += c;
    } else {
      flush();
    }
  }
  flush();
  std::string out;
  for (const std::string& w : words) out += w + " ";
  return out;
}

// The rows of `sql`'s first `columns` columns as text (NULL as "").
std::vector<std::vector<std::string>> Rows(Database& db, const std::string& sql, int columns) {
  auto s = db.Prepare(sql).value();
  std::vector<std::vector<std::string>> rows;
  while (s.Step().value()) {
    rows.emplace_back();
    for (int c = 0; c < columns; ++c)
      rows.back().push_back(s.ColumnIsNull(c) ? "" : s.ColumnText(c));
  }
  return rows;
}

// Every CHECK (...) of a CREATE TABLE statement, with balanced parentheses: the keyword as a
// word outside comments and string literals ('attention_check' is not one).
std::vector<std::string> ChecksOf(const std::string& create_table) {
  std::string text;  // without -- comments
  for (size_t i = 0; i < create_table.size(); ++i) {
    if (create_table.compare(i, 2, "--") == 0) {
      while (i < create_table.size() && create_table[i] != '\n') ++i;
    }
    if (i < create_table.size()) text += create_table[i];
  }
  auto word = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; };
  std::vector<std::string> checks;
  bool quoted = false;
  for (size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '\'') quoted = !quoted;
    if (quoted || Lower(text.substr(i, 5)) != "check" || (i > 0 && word(text[i - 1])) ||
        (i + 5 < text.size() && word(text[i + 5])))
      continue;
    size_t open = text.find_first_not_of(" \t\n", i + 5);
    if (open == std::string::npos || text[open] != '(') continue;
    int depth = 0;
    size_t end = open;
    for (; end < text.size(); ++end) {
      if (text[end] == '(') ++depth;
      if (text[end] == ')' && --depth == 0) break;
    }
    checks.push_back(text.substr(open, end - open + 1));
    i = end;
  }
  return checks;
}

Schema SqliteSchema(Database& db) {
  Schema schema;
  for (const auto& table :
       Rows(db,
            "SELECT name, sql FROM sqlite_master WHERE type = 'table' AND name NOT LIKE "
            "'sqlite_%' ORDER BY name",
            2)) {
    TableShape& shape = schema[table[0]];
    std::map<int, std::string> key;
    auto info =
        db.Prepare("SELECT name, type, \"notnull\", dflt_value, pk FROM pragma_table_info('" +
                   table[0] + "')")
            .value();
    while (info.Step().value()) {
      const int pk = static_cast<int>(info.ColumnInt(4));
      shape.columns[info.ColumnText(0)] = {
          TypeClass(info.ColumnText(1)), info.ColumnInt(2) != 0 || pk > 0,
          info.ColumnIsNull(3) ? "" : NormalDefault(info.ColumnText(3))};
      if (pk > 0) key[pk] = info.ColumnText(0);
    }
    for (const auto& [_, column] : key) shape.primary_key.push_back(column);
    auto indexes = db.Prepare("SELECT name, \"unique\", origin, partial FROM pragma_index_list('" +
                              table[0] + "')")
                       .value();
    while (indexes.Step().value()) {
      if (indexes.ColumnText(2) == "pk") continue;
      std::string columns;
      auto parts = db.Prepare("SELECT name FROM pragma_index_info('" + indexes.ColumnText(0) +
                              "') ORDER BY seqno")
                       .value();
      while (parts.Step().value()) columns += (columns.empty() ? "" : ",") + parts.ColumnText(0);
      shape.indexes.insert(std::string(indexes.ColumnInt(1) ? "unique" : "index") + "|" +
                           (indexes.ColumnInt(3) ? "partial" : "whole") + "|" + columns);
    }
    auto keys = db.Prepare(
                      "SELECT \"from\", \"table\", \"to\", on_delete FROM "
                      "pragma_foreign_key_list('" +
                      table[0] + "')")
                    .value();
    while (keys.Step().value())
      shape.foreign_keys.insert(keys.ColumnText(0) + "->" + keys.ColumnText(1) + "." +
                                keys.ColumnText(2) + " on delete " + keys.ColumnText(3));
    for (const std::string& check : ChecksOf(table[1])) shape.checks.insert(CheckWords(check));
  }
  return schema;
}

Schema PostgresSchema(Database& db) {
  Schema schema;
  for (const auto& c : Rows(db,
                            "SELECT table_name, column_name, data_type, is_nullable, "
                            "COALESCE(column_default, '') FROM information_schema.columns WHERE "
                            "table_schema = current_schema() ORDER BY table_name, "
                            "ordinal_position",
                            5))
    schema[c[0]].columns[c[1]] = {TypeClass(c[2]), c[3] == "NO", NormalDefault(c[4])};
  for (const auto& k : Rows(db,
                            "SELECT k.table_name, k.column_name FROM "
                            "information_schema.table_constraints t JOIN "
                            "information_schema.key_column_usage k ON k.constraint_name = "
                            "t.constraint_name AND k.table_schema = t.table_schema WHERE "
                            "t.constraint_type = 'PRIMARY KEY' AND t.table_schema = "
                            "current_schema() ORDER BY k.table_name, k.ordinal_position",
                            2))
    schema[k[0]].primary_key.push_back(k[1]);
  for (const auto& i :
       Rows(db,
            "SELECT t.relname, CASE WHEN x.indisunique THEN 'unique' ELSE 'index' END, CASE WHEN "
            "x.indpred IS NULL THEN 'whole' ELSE 'partial' END, (SELECT string_agg(a.attname, "
            "',' ORDER BY k.n) FROM unnest(x.indkey) WITH ORDINALITY AS k(attnum, n) JOIN "
            "pg_attribute a ON a.attrelid = t.oid AND a.attnum = k.attnum) FROM pg_index x JOIN "
            "pg_class t ON t.oid = x.indrelid JOIN pg_namespace s ON s.oid = t.relnamespace "
            "WHERE s.nspname = current_schema() AND NOT x.indisprimary",
            4))
    schema[i[0]].indexes.insert(i[1] + "|" + i[2] + "|" + i[3]);
  for (const auto& f : Rows(db,
                            "SELECT c.relname, a.attname, r.relname, b.attname, CASE "
                            "o.confdeltype WHEN 'c' THEN 'CASCADE' WHEN 'a' THEN 'NO ACTION' "
                            "ELSE o.confdeltype::text END FROM pg_constraint o JOIN pg_class c "
                            "ON c.oid = o.conrelid JOIN pg_class r ON r.oid = o.confrelid JOIN "
                            "pg_attribute a ON a.attrelid = o.conrelid AND a.attnum = "
                            "o.conkey[1] JOIN pg_attribute b ON b.attrelid = o.confrelid AND "
                            "b.attnum = o.confkey[1] JOIN pg_namespace s ON s.oid = "
                            "c.relnamespace WHERE o.contype = 'f' AND s.nspname = "
                            "current_schema()",
                            5))
    schema[f[0]].foreign_keys.insert(f[1] + "->" + f[2] + "." + f[3] + " on delete " + f[4]);
  for (const auto& k : Rows(db,
                            "SELECT c.relname, pg_get_constraintdef(o.oid) FROM pg_constraint o "
                            "JOIN pg_class c ON c.oid = o.conrelid JOIN pg_namespace s ON s.oid "
                            "= c.relnamespace WHERE o.contype = 'c' AND s.nspname = "
                            "current_schema()",
                            2))
    schema[k[0]].checks.insert(CheckWords(k[1]));
  return schema;
}

std::string Describe(const TableShape& t) {
  std::ostringstream out;
  for (const auto& [name, c] : t.columns)
    out << "  " << name << " " << c.type << (c.not_null ? " not null" : "")
        << (c.default_value.empty() ? "" : " default " + c.default_value) << "\n";
  out << "  primary key:";
  for (const auto& c : t.primary_key) out << " " << c;
  out << "\n";
  for (const auto& i : t.indexes) out << "  " << i << "\n";
  for (const auto& f : t.foreign_keys) out << "  " << f << "\n";
  for (const auto& c : t.checks) out << "  check " << c << "\n";
  return out.str();
}

TEST(SchemaEqualityTest, BothDialectsMigrateToTheSameSchema) {
  if (testing::SkipWithoutPostgres()) GTEST_SKIP() << "no PostgreSQL server for tests";
  TestDatabase sqlite(Backend::kSqlite, "schema"), postgres(Backend::kPostgres, "schema");
  auto lite = Database::Open(sqlite.target()).value();
  auto pg = Database::Open(postgres.target()).value();
  ASSERT_TRUE(Migrate(*lite).ok());
  ASSERT_TRUE(Migrate(*pg).ok());
  const Schema a = SqliteSchema(*lite), b = PostgresSchema(*pg);
  std::set<std::string> names;
  for (const auto& [name, _] : a) names.insert(name);
  for (const auto& [name, _] : b) names.insert(name);
  EXPECT_GE(names.size(), 17u);
  for (const std::string& name : names) {
    ASSERT_TRUE(a.count(name)) << name << " is only in PostgreSQL";
    ASSERT_TRUE(b.count(name)) << name << " is only in SQLite";
    EXPECT_EQ(a.at(name), b.at(name)) << "table " << name << "\nSQLite:\n"
                                      << Describe(a.at(name)) << "PostgreSQL:\n"
                                      << Describe(b.at(name));
  }
  // The comparison sees what it compares: a check, a default, an index and a key each.
  EXPECT_FALSE(a.at("participants").checks.empty());
  EXPECT_EQ(a.at("participants").columns.at("created_at").default_value, "now");
  EXPECT_TRUE(a.at("participants").indexes.count("unique|partial|study_id,prolific_pid"));
  EXPECT_TRUE(
      a.at("steps").foreign_keys.count("participant_id->participants.id on delete CASCADE"));
}

// A difference is found: a column added on one side only fails the comparison.
TEST(SchemaEqualityTest, AColumnOnOneSideIsADifference) {
  if (testing::SkipWithoutPostgres()) GTEST_SKIP() << "no PostgreSQL server for tests";
  TestDatabase sqlite(Backend::kSqlite, "schema_diff"), postgres(Backend::kPostgres, "schema_diff");
  auto lite = Database::Open(sqlite.target()).value();
  auto pg = Database::Open(postgres.target()).value();
  ASSERT_TRUE(Migrate(*lite).ok());
  ASSERT_TRUE(Migrate(*pg).ok());
  ASSERT_TRUE(pg->Exec("ALTER TABLE ratings ADD COLUMN note TEXT").ok());
  EXPECT_NE(SqliteSchema(*lite).at("ratings"), PostgresSchema(*pg).at("ratings"));
  EXPECT_EQ(SqliteSchema(*lite).at("answers"), PostgresSchema(*pg).at("answers"));
}

}  // namespace
}  // namespace scalestudy::store
