// A lab's server: several protocols of one studies folder served at once on one database
// (`serve --studies DIR`, cli/studies_folder.h): bots walk each, every route and download stays
// within its study, each study's media come from its own folder, and rereading the folder adds,
// closes and refuses as it says.
#include <gtest/gtest.h>
#include <httplib.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "analysis/study_measures.h"
#include "bot/study_bot.h"
#include "cli/studies_folder.h"
#include "http/study_server.h"
#include "store/admin_store.h"
#include "store/database.h"
#include "study/accounts.h"
#include "study/admin_auth.h"
#include "test_server.h"
#include "test_study.h"

namespace scalestudy::testing {
namespace {

using nlohmann::json;

constexpr char kToken[] = "0123456789abcdef-lab-admin";

class ManyStudiesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::filesystem::create_directories(dir_ + "/studies");
    admin_ = study::AdminAuth::Open(db_path(), std::string(kToken), nullptr).value();
  }
  void TearDown() override {
    if (server_) {
      server_->Stop();
      thread_.join();
    }
    std::filesystem::remove_all(dir_);
  }

  std::string db_path() const { return dir_ + "/lab.sqlite3"; }
  std::string file_of(const std::string& name) const { return dir_ + "/studies/" + name + ".json"; }

  // Writes the shipped protocol `shipped` into the studies folder as `name`.json (its set and a
  // video of its first trajectory in a folder of its own), with `edit` applied to its JSON.
  void WriteProtocol(const std::string& shipped, const std::string& name,
                     const std::function<void(json&)>& edit = nullptr) {
    const std::string files = dir_ + "/" + name;
    std::filesystem::create_directories(files);
    json protocol = ProtocolServedFrom(shipped, files);
    UseLightSampler(protocol);
    protocol["study"]["id"] = name;
    protocol["min_answer_ms"] = 0;
    if (edit) edit(protocol);
    const study::Protocol parsed = ShippedProtocol(shipped);
    std::ofstream(files + "/" + SetFor(parsed).ids()[0] + ".mp4") << "video of " << name;
    std::ofstream(file_of(name)) << protocol.dump(1);
  }

  void Serve(StudiesFolder& folder, bool with_reload) {
    http::ServerOptions options;
    options.web_dir = std::string(SCALESTUDY_SOURCE_DIR) + "/web";
    options.admin = admin_.get();
    options.registrations_per_minute = 0;
    if (with_reload) options.reload = [&folder] { return folder.Reread(); };
    server_ = std::make_unique<http::StudyServer>(folder.catalog(), options);
    port_ = server_->Bind("127.0.0.1", 0).value();
    thread_ = std::thread([this] { server_->Run(); });
  }
  StudiesFolderOptions FolderOptions() const {
    return {.database = db_path(),
            .secret_key = "0123456789abcdef0123456789abcdef",
            .allow_missing_videos = true};
  }
  std::string url() const { return "http://127.0.0.1:" + std::to_string(port_); }
  httplib::Headers admin() const { return {{"Authorization", std::string("Bearer ") + kToken}}; }

  bot::BotReport PlayBots(const std::string& study, const std::string& shipped, int n) {
    bot::BotOptions options;
    options.url = url();
    options.study = study;
    options.participants = n;
    options.concurrency = n;
    return bot::RunBots(options, SetFor(ShippedProtocol(shipped)));
  }

  const std::string dir_ = TempDir("many_studies");
  std::unique_ptr<study::AdminAuth> admin_;
  std::unique_ptr<http::StudyServer> server_;
  std::thread thread_;
  int port_ = 0;
};

TEST_F(ManyStudiesTest, TwoStudiesOnOneDatabaseAreWalkedByBotsAndStayApart) {
  WriteProtocol("demo_driver", "lab_driving");
  WriteProtocol("fetch_pilot", "lab_serving");
  StudiesFolder folder(FolderOptions());
  ASSERT_TRUE(folder.LoadFolder(dir_ + "/studies").ok());
  Serve(folder, false);

  const bot::BotReport driving = PlayBots("lab_driving", "demo_driver", 2);
  const bot::BotReport serving = PlayBots("lab_serving", "fetch_pilot", 3);
  ASSERT_EQ(driving.completed, 2) << (driving.runs.empty() ? "" : driving.runs[0].error);
  ASSERT_EQ(serving.completed, 3) << (serving.runs.empty() ? "" : serving.runs[0].error);

  httplib::Client api(url());
  const auto list = api.Get("/api/admin/studies", admin());
  ASSERT_EQ(list->status, 200);
  std::map<std::string, int> participants_of;
  for (const json& study : json::parse(list->body))
    participants_of[study["id"]] = study["participants"];
  EXPECT_EQ(participants_of, (std::map<std::string, int>{{"lab_driving", 2}, {"lab_serving", 3}}));

  // Each download holds its own study's participants only, and the two are disjoint.
  std::map<std::string, std::set<std::int64_t>> ids;
  for (const auto& [study, n] : participants_of) {
    const auto download = api.Get("/api/admin/studies/" + study + "/export.json", admin());
    ASSERT_EQ(download->status, 200);
    const json all = json::parse(download->body);
    ASSERT_EQ(all["participants"].size(), static_cast<size_t>(n)) << study;
    for (const json& row : all["participants"]) {
      EXPECT_EQ(row["study"], study);
      ids[study].insert(row["participant"].get<std::int64_t>());
    }
    for (const json& answer : all["answers"])
      EXPECT_TRUE(ids[study].count(answer["participant"].get<std::int64_t>())) << study;
  }
  for (std::int64_t id : ids["lab_driving"]) EXPECT_FALSE(ids["lab_serving"].count(id));

  // A participant of one study is no one in the other's routes: not shown, not deleted.
  const std::int64_t driver = *ids["lab_driving"].begin();
  const std::string other = "/api/admin/studies/lab_serving/participants/" + std::to_string(driver);
  EXPECT_EQ(api.Get(other, admin())->status, 404);
  httplib::Headers changing = admin();
  EXPECT_EQ(api.Delete(other, changing)->status, 404);
  EXPECT_EQ(
      api.Get("/api/admin/studies/lab_driving/participants/" + std::to_string(driver), admin())
          ->status,
      200);

  // Each study's media from its own folder; a study not served is a 404 everywhere.
  const std::string first = SetFor(ShippedProtocol("demo_driver")).ids()[0];
  EXPECT_EQ(api.Get("/media/lab_driving/" + first + ".mp4")->body, "video of lab_driving");
  const std::string fetch_first = SetFor(ShippedProtocol("fetch_pilot")).ids()[0];
  EXPECT_EQ(api.Get("/media/lab_serving/" + fetch_first + ".mp4")->body, "video of lab_serving");
  EXPECT_EQ(api.Get("/media/lab_other/" + first + ".mp4")->status, 404);
  EXPECT_EQ(api.Get("/api/studies/lab_other")->status, 404);
  EXPECT_EQ(api.Get("/api/admin/studies/lab_other/export.json", admin())->status, 404);
  // The root cannot guess which study a visitor wants.
  EXPECT_EQ(api.Get("/")->status, 404);
  // Each participant's link leads to their own study's steps (the page's title is the study's).
  for (const auto& [report, shipped] :
       {std::pair{&driving, "demo_driver"}, std::pair{&serving, "fetch_pilot"}}) {
    const auto step = api.Get("/api/participants/" + report->runs[0].token + "/step");
    ASSERT_EQ(step->status, 200);
    EXPECT_EQ(json::parse(step->body)["study"]["title"], ShippedProtocol(shipped).title);
  }
  EXPECT_EQ(api.Get("/api/participants/" + std::string(43, 'x') + "/step")->status, 404);
  // Without a folder to reread, the reload action is not offered.
  EXPECT_EQ(json::parse(api.Get("/api/admin/me", admin())->body)["can_reread_studies"], false);
  EXPECT_EQ(api.Post("/api/admin/reload", admin(), "", "application/json")->status, 404);
}

TEST_F(ManyStudiesTest, RereadingTheFolderAddsClosesAndKeepsWhatItCannotChange) {
  WriteProtocol("demo_driver", "lab_driving");
  StudiesFolder folder(FolderOptions());
  ASSERT_TRUE(folder.LoadFolder(dir_ + "/studies").ok());
  Serve(folder, true);
  httplib::Client api(url());
  ASSERT_EQ(api.Post("/api/studies/lab_driving/participants", "{}", "application/json")->status,
            201);

  EXPECT_EQ(json::parse(api.Get("/api/admin/me", admin())->body)["can_reread_studies"], true);
  // A new file, a change of a study with a participant that would break its stored answers (a
  // block removed), one that takes another's id.
  WriteProtocol("fetch_pilot", "lab_serving");
  WriteProtocol("demo_driver", "lab_driving", [](json& p) {
    p["study"]["title"] = "Changed";
    p["blocks"].erase(p["blocks"].size() - 1);
  });
  WriteProtocol("demo_driver", "lab_zcopy", [](json& p) { p["study"]["id"] = "lab_serving"; });
  auto reread = api.Post("/api/admin/reload", admin(), "", "application/json");
  ASSERT_EQ(reread->status, 200) << reread->body;
  json report = json::parse(reread->body);
  EXPECT_EQ(report["added"], json::array({"lab_serving"}));
  EXPECT_EQ(report["reloaded"], json::array());
  ASSERT_EQ(report["refused"].size(), 2u) << report.dump();
  // In the folder's order (by file name).
  EXPECT_EQ(report["refused"][0]["file"], file_of("lab_driving"));
  const std::string reason = report["refused"][0]["reason"];
  EXPECT_NE(reason.find("keeps being served"), std::string::npos) << reason;
  EXPECT_NE(reason.find("block 'validation' (position 3) was removed"), std::string::npos)
      << reason;
  EXPECT_EQ(report["refused"][1]["file"], file_of("lab_zcopy"));
  EXPECT_NE(report["refused"][1]["reason"].get<std::string>().find("already the study of"),
            std::string::npos);
  // The refused change left the running study as it was.
  EXPECT_NE(api.Get("/api/studies/lab_driving")->body.find("self-driving"), std::string::npos);
  // A harmless change (the title) becomes the study's version 2.
  WriteProtocol("demo_driver", "lab_driving", [](json& p) { p["study"]["title"] = "Changed"; });
  report = folder.Reread().value();
  EXPECT_EQ(report["reloaded"], json::array({"lab_driving"})) << report.dump();
  EXPECT_NE(api.Get("/api/studies/lab_driving")->body.find("Changed"), std::string::npos);
  const json progress = json::parse(api.Get("/api/admin/studies/lab_driving", admin())->body);
  EXPECT_EQ(progress["protocol_version"], 2);
  ASSERT_EQ(progress["protocol_versions"].size(), 2u) << progress.dump();
  EXPECT_EQ(progress["protocol_versions"][0]["participants"], 1);
  EXPECT_EQ(progress["protocol_versions"][1]["participants"], 0);
  EXPECT_EQ(api.Post("/api/studies/lab_serving/participants", "{}", "application/json")->status,
            201);

  // A removed file closes its study: listed, its data kept, no new participants.
  std::filesystem::remove(file_of("lab_serving"));
  std::filesystem::remove(file_of("lab_zcopy"));
  report = folder.Reread().value();
  EXPECT_EQ(report["closed"], json::array({"lab_serving"}));
  const auto closed = api.Post("/api/studies/lab_serving/participants", "{}", "application/json");
  EXPECT_EQ(closed->status, 403) << closed->body;
  const auto listed = json::parse(api.Get("/api/admin/studies", admin())->body);
  ASSERT_EQ(listed.size(), 2u);
  EXPECT_EQ(listed[1]["id"], "lab_serving");
  EXPECT_EQ(listed[1]["open"], false);
  EXPECT_EQ(listed[1]["participants"], 1);

  // The reread is an experimenter's change: a credential first, and from the dashboard's origin.
  EXPECT_EQ(api.Post("/api/admin/reload", "", "application/json")->status, 401);
}

TEST_F(ManyStudiesTest, AFileThatCannotBeServedIsRefusedAndTheOthersAreServed) {
  StudiesFolder empty(FolderOptions());
  auto loaded = empty.LoadFolder(dir_ + "/studies");
  ASSERT_FALSE(loaded.ok());
  EXPECT_NE(loaded.status().message().find("no protocol"), std::string::npos);
  EXPECT_FALSE(StudiesFolder(FolderOptions()).LoadFolder(dir_ + "/missing").ok());

  // A second file of one study id, and a protocol edited after its study had participants (as
  // before a restart): each refused with its file named, the others served.
  WriteProtocol("demo_driver", "lab_a");
  WriteProtocol("demo_driver", "lab_c");
  {
    StudiesFolder first(FolderOptions());
    ASSERT_TRUE(first.LoadFolder(dir_ + "/studies").ok());
    ASSERT_TRUE(first.catalog().Find("lab_c")->engine->CreateParticipant(json::object(), "").ok());
  }
  WriteProtocol("demo_driver", "lab_b", [](json& p) {
    p["study"]["id"] = "lab_a";
    p["study"]["title"] = "Another protocol under lab_a's id";
  });
  WriteProtocol("demo_driver", "lab_c", [](json& p) {
    p["blocks"][0]["feedback"] = {{"type", "soft_choice"}};
  });
  auto stored_sha = [&] {
    auto db = store::Database::Open(db_path()).value();
    return store::AdminStore(*db).StoredProtocolSha256("lab_a").value();
  };
  const auto lab_a_sha = stored_sha();
  StudiesFolder twice(FolderOptions());
  loaded = twice.LoadFolder(dir_ + "/studies");
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  // The refused second file did not store its protocol over the served one's.
  EXPECT_EQ(stored_sha(), lab_a_sha);
  EXPECT_EQ((*loaded)["added"], json::array({"lab_a"}));
  ASSERT_EQ((*loaded)["refused"].size(), 2u) << loaded->dump();
  EXPECT_EQ((*loaded)["refused"][0]["file"], file_of("lab_b"));
  EXPECT_NE((*loaded)["refused"][0]["reason"].get<std::string>().find(file_of("lab_a")),
            std::string::npos);
  EXPECT_EQ((*loaded)["refused"][1]["file"], file_of("lab_c"));
  EXPECT_NE((*loaded)["refused"][1]["reason"].get<std::string>().find(
                "version 1 has 1 participant whose stored answers would not fit it: block "
                "'scale_information' changed its feedback type from scale to soft_choice"),
            std::string::npos)
      << (*loaded)["refused"][1]["reason"];
  // Fixed (the edit undone), a reread serves it.
  WriteProtocol("demo_driver", "lab_c");
  std::filesystem::remove(file_of("lab_b"));
  const json reread = twice.Reread().value();
  EXPECT_EQ(reread["added"], json::array({"lab_c"})) << reread.dump();

  // Every file refused: nothing to serve, and the reasons say why.
  std::filesystem::remove(file_of("lab_a"));
  WriteProtocol("demo_driver", "lab_c",
                [](json& p) { p["blocks"][0]["feedback"]["epsilon"] = 0.2; });
  loaded = StudiesFolder(FolderOptions()).LoadFolder(dir_ + "/studies");
  ASSERT_FALSE(loaded.ok());
  EXPECT_NE(loaded.status().message().find("no study can be served"), std::string::npos)
      << loaded.status().message();
  EXPECT_FALSE(StudiesFolder(FolderOptions()).Reread().ok()) << "no folder, nothing to reread";
}

// An experimenter signed in to the server: the cookie of a login session.
struct SignedIn {
  std::string email;
  httplib::Headers headers;
};

class AccountsTest : public ManyStudiesTest {
 protected:
  // An account made as `scalestudy accounts add` makes it, its password set through its setup
  // link (the page's POST), which also logs it in.
  SignedIn Account(const std::string& email, const std::string& role = "experimenter") {
    auto db = store::Database::Open(db_path()).value();
    const study::SetupLink link = study::AddAccount(*db, email, role, "test").value();
    httplib::Client api(url());
    const auto set =
        api.Post("/admin/setup", "token=" + link.token + "&password=" + Password(email),
                 "application/x-www-form-urlencoded");
    EXPECT_EQ(set->status, 303);
    EXPECT_EQ(set->get_header_value("Location"), "/admin");
    return {email, {{"Cookie", SessionCookie(*set)}, {"Origin", url()}}};
  }
  static std::string Password(const std::string& email) { return "password of " + email; }
  static std::string SessionCookie(const httplib::Response& reply) {
    const std::string set_cookie = reply.get_header_value("Set-Cookie");
    return set_cookie.substr(0, set_cookie.find(';'));
  }
  void Grant(const std::string& email, const std::string& study, const std::string& role) {
    auto db = store::Database::Open(db_path()).value();
    ASSERT_TRUE(study::GrantStudyRole(*db, email, study, role, "test").ok());
  }
  // The status of every admin route of `study` for `who` (participant `id` where one is named).
  std::map<std::string, int> Statuses(const httplib::Headers& who, const std::string& study,
                                      std::int64_t id) {
    httplib::Client api(url());
    const std::string base = "/api/admin/studies/" + study;
    const std::string participant = base + "/participants/" + std::to_string(id);
    std::map<std::string, int> out;
    for (const std::string& path :
         {base, base + "/participants", participant, base + "/summary", base + "/export.json",
          base + "/export/participants.csv", base + "/audit"})
      out["GET " + path.substr(base.size())] = api.Get(path, who)->status;
    out["POST /close"] = api.Post(base + "/close", who, "", "application/json")->status;
    out["POST /open"] = api.Post(base + "/open", who, "", "application/json")->status;
    out["DELETE /participants/id"] = api.Delete(participant, who)->status;
    return out;
  }
};

TEST_F(AccountsTest, EachRoleSeesAndDoesWhatItMayAndANonMemberFindsNothing) {
  WriteProtocol("demo_driver", "lab_driving", [](json& p) {
    p["participants"]["store_recruitment_ids"] = true;  // a Prolific id to hide from viewers
    p["participants"]["store_user_agent"] = true;
  });
  WriteProtocol("fetch_pilot", "lab_serving");
  StudiesFolder folder(FolderOptions());
  ASSERT_TRUE(folder.LoadFolder(dir_ + "/studies").ok());
  Serve(folder, true);
  httplib::Client api(url());
  const auto registered = api.Post("/api/studies/lab_driving/participants",
                                   R"({"prolific_pid": "PPID-0123456789"})", "application/json");
  ASSERT_EQ(registered->status, 201);
  const std::int64_t id = json::parse(registered->body)["participant"];
  ASSERT_EQ(api.Post("/api/studies/lab_serving/participants", "{}", "application/json")->status,
            201);

  const SignedIn owner = Account("owner@lab.example");
  const SignedIn analyst = Account("Analyst@Lab.example");
  const SignedIn viewer = Account("viewer@lab.example");
  const SignedIn outsider = Account("outsider@lab.example");
  Grant(owner.email, "lab_driving", "owner");
  Grant("analyst@lab.example", "lab_driving", "analyst");
  Grant(viewer.email, "lab_driving", "viewer");
  Grant(outsider.email, "lab_serving", "owner");

  // Everyone lists only their own studies, with their role.
  auto listed = [&](const SignedIn& who) {
    std::vector<std::string> out;
    for (const json& s : json::parse(api.Get("/api/admin/studies", who.headers)->body))
      out.push_back(s["id"].get<std::string>() + ":" + s["role"].get<std::string>());
    return out;
  };
  EXPECT_EQ(listed(viewer), std::vector<std::string>{"lab_driving:viewer"});
  EXPECT_EQ(listed(outsider), std::vector<std::string>{"lab_serving:owner"});

  // A non-member: every route of the study is a 404, as for a study that does not exist.
  for (const auto& [route, status] : Statuses(outsider.headers, "lab_driving", id))
    EXPECT_EQ(status, 404) << route;
  // A viewer: the dashboard without identifying columns; no downloads, changes or audit log.
  const std::map<std::string, int> viewer_may = {{"GET ", 200},
                                                 {"GET /participants", 200},
                                                 {"GET /participants/" + std::to_string(id), 200},
                                                 {"GET /summary", 200},
                                                 {"GET /export.json", 403},
                                                 {"GET /export/participants.csv", 403},
                                                 {"GET /audit", 403},
                                                 {"POST /close", 403},
                                                 {"POST /open", 403},
                                                 {"DELETE /participants/id", 403}};
  EXPECT_EQ(Statuses(viewer.headers, "lab_driving", id), viewer_may);
  for (const std::string& path : std::vector<std::string>{
           "/participants", "/participants/" + std::to_string(id), "/summary"}) {
    const auto reply = api.Get("/api/admin/studies/lab_driving" + path, viewer.headers);
    EXPECT_EQ(reply->body.find("PPID-0123456789"), std::string::npos) << path;
  }
  // Nor the post-survey (its free text may identify); an analyst sees it.
  const std::string detail = "/api/admin/studies/lab_driving/participants/" + std::to_string(id);
  EXPECT_TRUE(json::parse(api.Get(detail, viewer.headers)->body)["post_survey"].is_null());
  EXPECT_TRUE(json::parse(api.Get(detail, analyst.headers)->body)["post_survey"].is_array());
  // The summary's charts keep their labels (the conditions', not a participant's).
  const json summary =
      json::parse(api.Get("/api/admin/studies/lab_driving/summary", viewer.headers)->body);
  ASSERT_FALSE(summary["conditions"].empty());
  for (const json& condition : summary["conditions"])
    EXPECT_TRUE(condition["label"].is_string()) << condition.dump();
  // An analyst: the dashboard with the ids, and the downloads; no changes.
  std::map<std::string, int> analyst_may = viewer_may;
  analyst_may["GET /export.json"] = analyst_may["GET /export/participants.csv"] = 200;
  EXPECT_EQ(Statuses(analyst.headers, "lab_driving", id), analyst_may);
  EXPECT_NE(api.Get("/api/admin/studies/lab_driving/participants", analyst.headers)
                ->body.find("PPID-0123456789"),
            std::string::npos);
  EXPECT_NE(api.Get("/api/admin/studies/lab_driving/export/participants.csv", analyst.headers)
                ->body.find("PPID-0123456789"),
            std::string::npos);
  // Rereading the studies is a superuser's.
  EXPECT_EQ(api.Post("/api/admin/reload", owner.headers, "", "application/json")->status, 403);
  EXPECT_EQ(api.Get("/api/admin/audit", owner.headers)->status, 403);
  // The owner: everything, the deletion last.
  for (const auto& [route, status] : Statuses(owner.headers, "lab_driving", id))
    EXPECT_EQ(status, 200) << route;
  EXPECT_EQ(
      api.Get("/api/admin/studies/lab_driving/participants/" + std::to_string(id), owner.headers)
          ->status,
      404)
      << "deleted";

  // The audit log: who did what in the study, from where; no route changes it.
  const json audit =
      json::parse(api.Get("/api/admin/studies/lab_driving/audit", owner.headers)->body);
  std::set<std::string> seen;
  for (const json& row : audit) {
    seen.insert(row["actor"].get<std::string>() + " " + row["action"].get<std::string>());
    EXPECT_EQ(row["study"], "lab_driving");
    if (row["actor"] != "test") {
      EXPECT_EQ(row["address"], "127.0.0.1") << row.dump();
    }
  }
  for (const char* expected :
       {"test member_grant", "analyst@lab.example export", "analyst@lab.example download",
        "owner@lab.example close", "owner@lab.example open", "owner@lab.example export",
        "owner@lab.example delete_participant"})
    EXPECT_TRUE(seen.count(expected)) << expected << " in " << audit.dump();
  for (const auto& row : audit) EXPECT_NE(row["actor"], "outsider@lab.example");
  const auto csv = api.Get("/api/admin/studies/lab_driving/audit.csv", owner.headers);
  ASSERT_EQ(csv->status, 200);
  EXPECT_TRUE(csv->body.starts_with("id,at,actor,action,study,detail,address")) << csv->body;
  EXPECT_EQ(static_cast<size_t>(std::count(csv->body.begin(), csv->body.end(), '\n')),
            audit.size() + 1);
  EXPECT_EQ(api.Get("/api/admin/studies/lab_driving/audit.csv", analyst.headers)->status, 403);
  EXPECT_EQ(api.Delete("/api/admin/studies/lab_driving/audit", owner.headers)->status, 404);
  EXPECT_EQ(api.Put("/api/admin/studies/lab_driving/audit", owner.headers, "[]", "application/json")
                ->status,
            404);
  const json server_log = json::parse(api.Get("/api/admin/audit", admin())->body);
  std::set<std::string> server_actions;
  for (const json& row : server_log) server_actions.insert(row["action"]);
  for (const char* action : {"account_add", "account_setup", "member_grant", "close"})
    EXPECT_TRUE(server_actions.count(action)) << action;
}

TEST_F(AccountsTest, LoginByEmailAndPasswordDisablingAndResettingAnAccount) {
  WriteProtocol("demo_driver", "lab_driving");
  StudiesFolder folder(FolderOptions());
  ASSERT_TRUE(folder.LoadFolder(dir_ + "/studies").ok());
  Serve(folder, false);
  const SignedIn first = Account("person@lab.example");
  Grant(first.email, "lab_driving", "owner");
  httplib::Client api(url());
  auto login = [&](const std::string& email, const std::string& password) {
    return api.Post("/admin/login", "email=" + email + "&password=" + password,
                    "application/x-www-form-urlencoded");
  };
  const auto wrong = login("person@lab.example", "not the password");
  EXPECT_EQ(wrong->get_header_value("Location"), "/admin?login=failed");
  EXPECT_EQ(login("nobody@lab.example", "whatever at all")->get_header_value("Location"),
            "/admin?login=failed");
  const auto right = login("person@lab.example", Password("person@lab.example"));
  ASSERT_EQ(right->get_header_value("Location"), "/admin");
  const httplib::Headers session = {{"Cookie", SessionCookie(*right)}};
  const json me = json::parse(api.Get("/api/admin/me", session)->body);
  EXPECT_EQ(me["email"], "person@lab.example");
  EXPECT_EQ(me["role"], "experimenter");
  // The password never in the URL.
  EXPECT_EQ(api.Post("/admin/login?email=person@lab.example&password=x", "", "text/plain")->status,
            400);

  // Disabled: every session of the account stops at once, and it cannot log in.
  auto db = store::Database::Open(db_path()).value();
  ASSERT_TRUE(study::SetAccountDisabled(*db, "person@lab.example", true, "test").ok());
  EXPECT_EQ(api.Get("/api/admin/studies/lab_driving", session)->status, 401);
  EXPECT_EQ(api.Get("/api/admin/studies/lab_driving", first.headers)->status, 401);
  EXPECT_EQ(
      login("person@lab.example", Password("person@lab.example"))->get_header_value("Location"),
      "/admin?login=failed");
  ASSERT_TRUE(study::SetAccountDisabled(*db, "person@lab.example", false, "test").ok());
  // Reset: the old password stops working; the new link sets a new one, once.
  const study::SetupLink reset = study::ResetAccount(*db, "person@lab.example", "test").value();
  EXPECT_EQ(
      login("person@lab.example", Password("person@lab.example"))->get_header_value("Location"),
      "/admin?login=failed");
  const auto set = api.Post("/admin/setup", "token=" + reset.token + "&password=a-new-password",
                            "application/x-www-form-urlencoded");
  EXPECT_EQ(set->get_header_value("Location"), "/admin");
  EXPECT_EQ(api.Post("/admin/setup", "token=" + reset.token + "&password=another-password",
                     "application/x-www-form-urlencoded")
                ->get_header_value("Location"),
            "/admin/setup?error=link");
  EXPECT_EQ(login("person@lab.example", "a-new-password")->get_header_value("Location"), "/admin");

  // The admin token cannot be guessed at the API: after 10 wrong Bearer tokens in a minute, even
  // the right one waits (the form's failures above are counted apart).
  for (int i = 0; i < 10; ++i)
    EXPECT_EQ(
        api.Get("/api/admin/me", {{"Authorization", "Bearer guess-" + std::to_string(i)}})->status,
        401);
  const auto held = api.Get("/api/admin/me", admin());
  EXPECT_EQ(held->status, 429);
  EXPECT_GT(std::stol(held->get_header_value("Retry-After")), 0);
  EXPECT_EQ(api.Get("/api/admin/me", session)->status, 401) << "the disabled session stays out";

  // Only the argon2id hash is stored.
  auto stored = db->Prepare("SELECT password_hash FROM accounts").value();
  ASSERT_TRUE(stored.Step().value());
  EXPECT_TRUE(stored.ColumnText(0).starts_with("$argon2id$")) << stored.ColumnText(0);
  // The audit log has the failed logins (by the address they came from) and the account changes.
  std::set<std::string> actions;
  const std::vector<store::AuditRow> log = admin_->AuditLog(std::nullopt).value();
  for (const store::AuditRow& row : log) actions.insert(row.actor + " " + row.action);
  for (const char* expected : {"person@lab.example login_failed", "nobody@lab.example login_failed",
                               "person@lab.example login", "test account_disable",
                               "test account_reset", "person@lab.example account_setup"})
    EXPECT_TRUE(actions.count(expected)) << expected;
}

// A preview run (the study's preview link): the whole study with its real learning, marked in
// every export table, without a slot of the study's counter, a place in the counts or in the
// analysis, deleted in one action.
TEST_F(AccountsTest, APreviewRunLeavesTheSlotsCountsAndAnalysisAsTheyWere) {
  WriteProtocol("demo_driver", "lab_driving");
  StudiesFolder folder(FolderOptions());
  ASSERT_TRUE(folder.LoadFolder(dir_ + "/studies").ok());
  Serve(folder, false);
  httplib::Client api(url());
  ASSERT_EQ(PlayBots("lab_driving", "demo_driver", 2).completed, 2);
  const std::string study = "/api/admin/studies/lab_driving";
  const json before = json::parse(api.Get(study, admin())->body);
  const std::string link = before["preview_link"];
  ASSERT_TRUE(link.starts_with("/s/lab_driving?preview=")) << link;
  const std::string key = link.substr(link.find('=') + 1);
  auto measured = [&] {
    auto db = store::Database::Open(db_path()).value();
    const auto served = folder.catalog().Find("lab_driving");
    return analysis::MeasureStudy(*db, served->engine->protocol(),
                                  served->engine->context().learner(),
                                  analysis::PosteriorSource::kStoredOrReplay, false)
        .value()
        .size();
  };
  ASSERT_EQ(measured(), 2u);

  // A wrong key is refused; the right one, even while the study is closed, makes a preview.
  EXPECT_EQ(api.Post("/api/studies/lab_driving/participants", R"({"preview": "guess"})",
                     "application/json")
                ->status,
            422);
  ASSERT_EQ(api.Post(study + "/close", admin(), "", "application/json")->status, 200);
  bot::BotOptions previews;
  previews.url = url();
  previews.study = "lab_driving";
  previews.participants = 2;
  previews.preview_key = key;
  ASSERT_EQ(bot::RunBots(previews, SetFor(ShippedProtocol("demo_driver"))).completed, 2);
  ASSERT_EQ(api.Post(study + "/open", admin(), "", "application/json")->status, 200);

  // The counts and the analysis are those of before; the previews are counted apart.
  const json after = json::parse(api.Get(study, admin())->body);
  for (const char* count : {"participants", "completed", "answers"})
    EXPECT_EQ(after[count], before[count]) << count;
  EXPECT_EQ(after["previews"], 2);
  EXPECT_EQ(measured(), 2u);
  const json list = json::parse(api.Get(study + "/participants", admin())->body);
  EXPECT_EQ(list["counts"]["total"], 2);
  EXPECT_EQ(list["counts"]["completed"], 2);
  EXPECT_EQ(list["counts"]["previews"], 2);
  // The next real participant takes the next slot of the study's counter: previews took none.
  const auto next = api.Post("/api/studies/lab_driving/participants", "{}", "application/json");
  ASSERT_EQ(next->status, 201);
  auto db = store::Database::Open(db_path()).value();
  auto slot =
      db->Prepare("SELECT counterbalance_slot FROM participants WHERE id = " +
                  std::to_string(json::parse(next->body)["participant"].get<std::int64_t>()))
          .value();
  ASSERT_TRUE(slot.Step().value());
  EXPECT_EQ(slot.ColumnInt(0), 2);

  // Every export table with participants marks them: 1 for the previews, 0 for the others.
  const json all = json::parse(api.Get(study + "/export.json", admin())->body);
  int tables = 0;
  for (const auto& [name, rows] : all.items()) {
    if (name == "study" || rows.empty() || !rows[0].contains("participant")) continue;
    ++tables;
    std::set<int> marks;
    for (const json& row : rows) {
      ASSERT_TRUE(row.contains("preview")) << name;
      marks.insert(row["preview"].get<int>());
    }
    EXPECT_EQ(marks, (std::set<int>{0, 1})) << name;
  }
  EXPECT_GE(tables, 6);

  // One action deletes them all, and only them.
  const auto deleted = api.Delete(study + "/previews", admin());
  ASSERT_EQ(deleted->status, 200);
  EXPECT_EQ(json::parse(deleted->body)["deleted"], 2);
  const json cleared = json::parse(api.Get(study, admin())->body);
  EXPECT_EQ(cleared["previews"], 0);
  EXPECT_EQ(cleared["participants"], 3);
}

}  // namespace
}  // namespace scalestudy::testing
