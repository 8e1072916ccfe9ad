#include "http/study_server.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <sstream>

#include "export/codebook.h"
#include "export/table_formats.h"
#include "http/api_error.h"
#include "http/form_body.h"
#include "http/static_files.h"
#include "study/message_catalog.h"
#include "study/steps/step_type.h"
#include "study/token.h"

namespace scalestudy::http {
namespace {

using nlohmann::json;

json RegistrationJson(const study::Registration& r) {
  return {{"token", r.token},
          {"url", "/p/" + r.token},
          {"resumed", r.resumed},
          {"participant", r.participant}};
}

json StudyInfoJson(const study::StudyInfo& info) {
  return {{"id", info.id},
          {"title", info.title},
          {"open", info.open},
          {"language", info.language},
          {"dir", study::TextDirection(info.language)}};
}

// Refuses (422, the body) a body on a route whose path says all it does (open, close, a
// deletion, a reread): {"open": false} sent to /open must not open the study quietly. An empty
// body or {} is none.
bool RefusedBody(const Request& req, Response& res) {
  const auto first = req.body.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return false;
  const json body = json::parse(req.body, nullptr, false);
  if (body.is_object() && body.empty()) return false;
  SendError(res, 422, "", "this route takes no body: its path says what it does");
  return true;
}

json ProgressJson(const study::StudyProgress& progress) {
  json out = StudyInfoJson(progress.info);
  out["participants"] = progress.participants;
  out["completed"] = progress.completed;
  out["answers"] = progress.answers;
  out["previews"] = progress.previews;
  out["preview_link"] = progress.preview_link;
  out["protocol_version"] = progress.protocol_version;
  out["protocol_versions"] = json::array();
  for (const auto& v : progress.versions)
    out["protocol_versions"].push_back({{"version", v.version},
                                        {"protocol_sha256", v.protocol_sha256},
                                        {"created_at", v.created_at},
                                        {"participants", v.participants - v.previews},
                                        {"previews", v.previews}});
  return out;
}

// `handler(req, res, study, body)` with the request's body parsed: nested too deep or not JSON is
// a 400 before the engine sees it; an empty body is {} when `empty_is_object` (registration).
template <typename Handler>
auto WithJsonBody(Handler handler, bool empty_is_object = false) {
  return [handler, empty_is_object](const Request& req, Response& res, ServedStudy& study) {
    if (!JsonNestingWithin(req.body, kMaxJsonDepth)) {
      SendError(res, 400, "",
                "JSON nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
      return;
    }
    const json body = req.body.empty() && empty_is_object ? json::object()
                                                          : json::parse(req.body, nullptr, false);
    if (body.is_discarded()) {
      SendError(res, 400, "", "the body is not valid JSON");
      return;
    }
    handler(req, res, study, body);
  };
}

// Sends `result`'s value as JSON (`to_json` converts it) with `status`, or its error.
template <typename T, typename ToJson>
void Send(Response& res, const base::StatusOr<T>& result, ToJson to_json, int status = 200) {
  if (!result.ok()) return SendStatus(res, result.status());
  SendJson(res, status, to_json(*result));
}

}  // namespace

static constexpr char kAdminCookie[] = "scalestudy_admin";
static constexpr const char* kAdminCookiePaths[] = {"/admin", "/api/admin"};
// Only the server's own files: no inline script or style, no framing (web/ is written for it).
static constexpr char kContentSecurityPolicy[] =
    "default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' data:; "
    "media-src 'self'; connect-src 'self'; object-src 'none'; base-uri 'none'; "
    "form-action 'self'; frame-ancestors 'none'";

// The value of cookie `name` in a Cookie header ("a=1; b=2"), or "".
static std::string CookieValue(const std::string& header, const std::string& name) {
  size_t at = 0;
  while (at < header.size()) {
    while (at < header.size() && (header[at] == ' ' || header[at] == ';')) ++at;
    const size_t end = std::min(header.find(';', at), header.size());
    const std::string pair = header.substr(at, end - at);
    if (pair.rfind(name + "=", 0) == 0) return pair.substr(name.size() + 1);
    at = end;
  }
  return "";
}

std::string MaskTokens(const std::string& path) {
  std::string out = path;
  for (const std::string prefix : {"/p/", "/participants/"}) {
    for (size_t at = out.find(prefix); at != std::string::npos; at = out.find(prefix, at + 1)) {
      const size_t start = at + prefix.size();
      size_t end = start;
      while (end < out.size() && out[end] != '/') ++end;
      const std::string_view segment = std::string_view(out).substr(start, end - start);
      // A link however it arrived (a pasted one often ends in punctuation); not an admin
      // route's numeric participant id.
      const bool number =
          !segment.empty() &&
          std::all_of(segment.begin(), segment.end(), [](char c) { return c >= '0' && c <= '9'; });
      if (!segment.empty() && !number) out.replace(start, end - start, "{token}");
    }
  }
  // The path is decoded: control bytes (a %0a, a %00) are written as %XX, so a request cannot
  // write lines of its own into the log.
  std::string escaped;
  for (unsigned char c : out) {
    if (c < 0x20 || c == 0x7f) {
      char hex[4];
      std::snprintf(hex, sizeof(hex), "%%%02X", c);
      escaped += hex;
    } else {
      escaped += static_cast<char>(c);
    }
  }
  return escaped;
}

// One engine, not owned: the caller's engine outlives the server.
static std::unique_ptr<StudyCatalog> CatalogOf(study::StudyEngine& engine,
                                               const std::string& videos_dir) {
  auto catalog = std::make_unique<StudyCatalog>();
  catalog->Put(std::make_shared<ServedStudy>(
      std::shared_ptr<study::StudyEngine>(&engine, [](study::StudyEngine*) {}), videos_dir));
  return catalog;
}

StudyServer::StudyServer(StudyCatalog& catalog, ServerOptions options)
    : catalog_(catalog), options_(std::move(options)) {
  Init();
}

StudyServer::StudyServer(study::StudyEngine& engine, ServerOptions options)
    : own_catalog_(CatalogOf(engine, options.videos_dir)),
      catalog_(*own_catalog_),
      options_(std::move(options)) {
  if (!options_.failure_log)
    options_.failure_log = [&engine](const std::string& line) { engine.Log(line); };
  Init();
}

void StudyServer::Init() {
  Routes();
  FileRoutes();
  AdminRoutes();
  AdminPageRoutes();
  HttpServerOptions http;
  http.io_threads = options_.io_threads;
  http.worker_threads = options_.threads;
  http.max_body_bytes = options_.max_body_bytes;
  http.max_header_bytes = kMaxHeaderBytes;
  http.max_header_count = kMaxHeaderCount;
  http.request_deadline = options_.request_deadline;
  http.keep_alive_timeout = options_.keep_alive_timeout;
  http.max_connections = options_.max_connections;
  // On every response. Participant tokens are in page URLs: no Referer may carry them away.
  http.default_headers = {{"Content-Security-Policy", kContentSecurityPolicy},
                          {"X-Content-Type-Options", "nosniff"},
                          {"Referrer-Policy", "no-referrer"},
                          {"X-Frame-Options", "DENY"},
                          {"Cross-Origin-Opener-Policy", "same-origin"}};
  if (options_.log) {
    http.request_log = [log = options_.log](const Request& req, int status, double ms) {
      char line[64];
      std::snprintf(line, sizeof(line), " %d %.1f ms", status, ms);
      log((req.method.empty() ? std::string("-") : req.method) + " " +
          (req.path.empty() ? std::string("-") : MaskTokens(req.path)) + line);
    };
  }
  http.notice = [this](const std::string& line) { Fail(line); };
  server_ = std::make_unique<HttpServer>(router_, std::move(http));
}

void StudyServer::Fail(const std::string& line) const {
  if (options_.failure_log) options_.failure_log(line);
}

StudyServer::~StudyServer() = default;

base::StatusOr<int> StudyServer::Bind(const std::string& host, int port) {
  return server_->Bind(host, port);
}

void StudyServer::Run() { server_->Run(); }

void StudyServer::Stop() { server_->Stop(); }

void StudyServer::Routes() {
  Router& s = router_;

  // Links are guessed slowly: an address with many unknown-token answers waits.
  s.SetPreRouting([this](const Request& req, Response& res) {
    if (req.path.rfind("/api/participants/", 0) != 0) return false;
    const long wait = unknown_tokens_.RetryAfterSeconds(ClientAddress(req));
    if (wait <= 0) return false;
    SendTooManyRequests(res, "token", "too many unknown participant links from this address", wait);
    return true;
  });
  s.SetErrorBody([](const Request& req, Response& res) {
    if (req.path.rfind("/api/", 0) == 0) {
      const std::string message = res.status == 413   ? "the request body is too large"
                                  : res.status == 404 ? "no such route"
                                                      : "request rejected";
      res.SetContent(ErrorBody("", message), "application/json");
    } else {
      res.SetContent(std::to_string(res.status) + "\n", "text/plain");
    }
  });

  s.Get(
      "/healthz",
      [](const Request&, Response& res) {
        res.SetHeader("Cache-Control", "no-store");
        res.SetContent(R"({"status":"ok"})", "application/json");
      },
      RunOn::kIoThread);
  ParticipantRoutes();
}

// The JSON API, on the worker pool (the engine waits for the database, the learning gate and
// participants' locks).
void StudyServer::ParticipantRoutes() {
  Router& s = router_;
  s.Get(R"(/api/studies/([^/]+))", OfStudy([](const Request&, Response& res, ServedStudy& study) {
          Send(res, study.engine->Info(), StudyInfoJson);
        }));
  s.Post(R"(/api/studies/([^/]+)/participants)",
         OfStudy(WithJsonBody(
             [this](const Request& req, Response& res, ServedStudy& study, const json& body) {
               // Each address may register so many per minute: a script cannot fill the cap or
               // the counterbalancing slots.
               if (const long wait = registrations_.Acquire(ClientAddress(req)); wait > 0) {
                 SendTooManyRequests(res, "", "too many registrations from this address", wait);
                 return;
               }
               auto registration = study.engine->CreateParticipant(body, req.Header("User-Agent"));
               Send(res, registration, RegistrationJson,
                    registration.ok() && !registration->resumed ? 201 : 200);
             },
             true)));
  s.Get(R"(/api/participants/([^/]+)/step)",
        OfParticipant([this](const Request& req, Response& res, ServedStudy& study) {
          auto step = study.engine->CurrentStep(req.captures[1]);
          if (!step.ok()) return SendParticipantError(req, res, step.status());
          SendJson(res, 200, *step);
        }));
  s.Post(R"(/api/participants/([^/]+)/steps/([^/]+))",
         OfParticipant(WithJsonBody(
             [this](const Request& req, Response& res, ServedStudy& study, const json& body) {
               auto reply = study.engine->SubmitStep(req.captures[1], req.captures[2], body);
               if (!reply.ok()) return SendParticipantError(req, res, reply.status());
               json out = reply->fields;
               out["next"] = reply->next;
               SendJson(res, 200, out);
             })));

  s.Post(R"(/api/participants/([^/]+)/withdraw)",
         OfParticipant(WithJsonBody(
             [this](const Request& req, Response& res, ServedStudy& study, const json& body) {
               auto deleted = study.engine->Withdraw(req.captures[1], body);
               if (!deleted.ok()) return SendParticipantError(req, res, deleted.status());
               SendJson(res, 200, {{"deleted", *deleted}});
             })));
  // The page's events (visibility, focus, reloads, replays, syncs, video failures), batched;
  // sent with navigator.sendBeacon when the page is hidden, so its reply is often not read.
  s.Post(R"(/api/participants/([^/]+)/events)",
         OfParticipant(WithJsonBody(
             [this](const Request& req, Response& res, ServedStudy& study, const json& body) {
               auto stored = study.engine->RecordClientEvents(req.captures[1], body);
               if (!stored.ok()) return SendParticipantError(req, res, stored.status());
               SendJson(res, 200, {{"stored", *stored}});
             })));
}

// Files (media, pages, assets) are answered on the I/O thread: they only open a file, which the
// HTTP layer streams.
void StudyServer::FileRoutes() {
  Router& s = router_;
  constexpr RunOn kFiles = RunOn::kIoThread;
  // Media: only <id>.mp4 and <id>.jpg of the study's trajectory set, from its own folder.
  s.Get(R"(/media/([^/]+)/([^/]+)\.(mp4|jpg))",
        [this](const Request& req, Response& res) {
          const std::string id = req.captures[2];
          const std::shared_ptr<ServedStudy> study = catalog_.Find(req.captures[1]);
          if (!study || study->engine->set().IndexOf(id) < 0 || !IsPlainFileName(id)) {
            res.status = 404;
            res.SetContent("not found\n", "text/plain");
            return;
          }
          ServeFile(req, res, study->videos_dir + "/" + id + "." + req.captures[3],
                    "public, max-age=86400");
        },
        kFiles);

  // Pages: the participant entry link, the participant page, and web/assets.
  auto page = [this](const std::string& file) {
    return [this, file](const Request& req, Response& res) {
      ServeFile(req, res, options_.web_dir + "/" + file, "no-cache");
    };
  };
  // The root leads to the study when there is one; with several, each has its own link.
  s.Get(
      "/",
      [this](const Request&, Response& res) {
        const auto studies = catalog_.All();
        if (studies.size() == 1) {
          res.SetRedirect("/s/" + studies.front()->id());
          return;
        }
        res.status = 404;
        res.SetContent("not found: open your study's own link\n", "text/plain");
      },
      kFiles);
  s.Get(R"(/s/([^/]+))", page("start.html"), kFiles);
  s.Get(R"(/p/([^/]+))", page("participant.html"), kFiles);
  // Browsers ask for /favicon.ico whatever the pages link; the pages link the same file.
  s.Get(
      "/favicon.ico",
      [this](const Request& req, Response& res) {
        ServeFile(req, res, options_.web_dir + "/assets/favicon.svg", "no-cache");
      },
      kFiles);
  // web/assets, and web/i18n: the pages' message catalogs (<language>.json).
  for (const char* folder : {"assets", "i18n"}) {
    s.Get(
        std::string("/") + folder + "/([^/]+)",
        [this, folder](const Request& req, Response& res) {
          const std::string name = req.captures[1];
          if (!IsPlainFileName(name)) {
            res.status = 404;
            return;
          }
          ServeFile(req, res, options_.web_dir + "/" + folder + "/" + name, "no-cache");
        },
        kFiles);
  }
}

std::string StudyServer::ClientAddress(const Request& req) const {
  if (options_.behind_proxy && req.HasHeader("X-Forwarded-For")) {
    const std::string forwarded = req.Header("X-Forwarded-For");
    const size_t comma = forwarded.rfind(',');
    std::string last = comma == std::string::npos ? forwarded : forwarded.substr(comma + 1);
    while (!last.empty() && last.front() == ' ') last.erase(0, 1);
    return last;
  }
  return req.remote_address;
}

void StudyServer::SendParticipantError(const Request& req, Response& res,
                                       const base::Status& error) {
  if (error.code() == base::StatusCode::kNotFound && error.field() == "token")
    unknown_tokens_.Record(ClientAddress(req));
  SendStatus(res, error);
}

Handler StudyServer::OfStudy(StudyHandler handler) const {
  return [this, handler = std::move(handler)](const Request& req, Response& res) {
    const std::shared_ptr<ServedStudy> study =
        req.captures.size() < 2 ? nullptr : catalog_.Find(req.captures[1]);
    if (!study) return SendStatus(res, base::Status::NotFound("study", "no such study"));
    handler(req, res, *study);
  };
}

Handler StudyServer::OfParticipant(StudyHandler handler) {
  return [this, handler = std::move(handler)](const Request& req, Response& res) {
    auto study = catalog_.ForToken(req.captures[1]);
    if (!study.ok()) return SendStatus(res, study.status());
    if (!*study)
      return SendParticipantError(req, res,
                                  base::Status::NotFound("token", "unknown participant link"));
    handler(req, res, **study);
  };
}

StudyServer::AdminRequest StudyServer::Admin(const Request& req) const {
  if (options_.admin == nullptr) return {};
  const std::string authorization = req.Header("Authorization");
  constexpr std::string_view kBearer = "Bearer ";
  if (authorization.rfind(kBearer, 0) == 0 &&
      options_.admin->CheckToken(std::string_view(authorization).substr(kBearer.size())))
    return {AdminCredential::kBearerToken, {}};
  const std::string cookie = CookieValue(req.Header("Cookie"), kAdminCookie);
  if (cookie.empty()) return {};
  if (auto who = options_.admin->Session(cookie)) return {AdminCredential::kSessionCookie, *who};
  return {};
}

void StudyServer::Audit(const Request& req, const std::string& actor, const std::string& action,
                        const std::optional<std::string>& study_id,
                        const std::string& detail) const {
  if (options_.admin == nullptr) return;
  if (base::Status s = options_.admin->Audit(actor, action, study_id, detail, ClientAddress(req));
      !s.ok())
    Fail("storage error (audit log, " + action + " by " + actor + "): " + s.message());
}

bool StudyServer::OverTls(const Request& req) const {
  return options_.behind_proxy && req.Header("X-Forwarded-Proto") == "https";
}

bool StudyServer::FromOwnOrigin(const Request& req) const {
  const std::string host = req.Header("Host");
  if (host.empty()) return false;
  const std::string own = (OverTls(req) ? "https://" : "http://") + host;
  if (req.HasHeader("Origin")) return req.Header("Origin") == own;
  // Without Origin, the Referer's scheme://host[:port] part.
  const std::string referer = req.Header("Referer");
  return referer.size() >= own.size() && referer.compare(0, own.size(), own) == 0 &&
         (referer.size() == own.size() || referer[own.size()] == '/');
}

// Experimenters: every route checks the admin token (Bearer header) or a login session (cookie);
// with the cookie, routes that change something also check that the request comes from this
// server's own pages (Origin or Referer), so another site cannot make the browser change them.
Handler StudyServer::Guarded(AdminHandler handler, bool changes) const {
  return [this, handler = std::move(handler), changes](const Request& req, Response& res) {
    // Wrong Bearer tokens are limited as failed logins are: an address that guesses is held off
    // (429), whatever it presents meanwhile.
    const bool bearer = req.Header("Authorization").rfind("Bearer ", 0) == 0;
    const std::string address = bearer ? ClientAddress(req) : std::string();
    if (bearer) {
      if (const long wait = bearer_failures_.RetryAfterSeconds(address); wait > 0)
        return SendTooManyRequests(res, "Authorization", "too many failed logins from this address",
                                   wait);
    }
    const AdminRequest admin = Admin(req);
    if (bearer && admin.credential != AdminCredential::kBearerToken) {
      bearer_failures_.Record(address);
      Audit(req, "admin token", "login_failed", std::nullopt, "wrong Bearer token");
    }
    if (admin.credential == AdminCredential::kNone) {
      SendError(res, 401, "Authorization",
                "admin token required: Authorization: Bearer <token>, or log in at /admin");
      return;
    }
    if (changes && admin.credential == AdminCredential::kSessionCookie && !FromOwnOrigin(req)) {
      SendError(res, 403, "Origin",
                "this change must come from the dashboard's own page (the request's Origin "
                "is not this server's); open /admin here, or use Authorization: Bearer");
      return;
    }
    handler(req, res, admin.who);
  };
}

Handler StudyServer::AdminOfStudy(study::StudyRole needed, AdminStudyHandler handler,
                                  bool changes) const {
  return Guarded(
      [this, needed, handler = std::move(handler)](const Request& req, Response& res,
                                                   const study::AdminIdentity& who) {
        const std::shared_ptr<ServedStudy> study = catalog_.Find(req.captures[1]);
        auto role = study ? options_.admin->RoleIn(who, study->id())
                          : base::StatusOr<std::optional<study::StudyRole>>(std::nullopt);
        if (!role.ok()) {
          Fail("storage error (study role of " + who.Actor() + "): " + role.status().message());
          return SendStatus(res, base::Status::Unavailable(
                                     "your access could not be checked right now; try again"));
        }
        if (!*role) return SendStatus(res, base::Status::NotFound("study", "no such study"));
        if (**role < needed)
          return SendError(res, 403, "role",
                           "your role in this study (" + std::string(study::ToString(**role)) +
                               ") does not allow this; it needs " +
                               std::string(study::ToString(needed)));
        handler(req, res, *study, StudyAccess{who, **role});
      },
      changes);
}

namespace {

// The participant id of an admin route's path: a positive decimal integer as the store numbers
// participants (no sign, no leading zero, at most 18 digits). Anything else names no participant:
// the answer of an unknown id (404, field "participant"), so "0004" is not participant 4.
base::StatusOr<std::int64_t> ParticipantIdOfPath(const std::string& text) {
  const bool canonical =
      !text.empty() && text.size() <= 18 && text[0] != '0' &&
      std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
  if (!canonical)
    return base::Status::NotFound("participant",
                                  "no such participant (an id is a positive integer)");
  return std::stoll(text);
}

// What a viewer may not see of a participant (identifying columns, and the post-survey's free
// text): nulled in `participant`, one participant's object of the dashboard's data. (The summary
// has no participant's.)
void HideIdentifyingFields(json& participant) {
  static const char* const kIdentifying[] = {
      "label",           "prolific_pid",        "prolific_study_id", "prolific_session_id",
      "mturk_worker_id", "mturk_assignment_id", "user_agent",        "post_survey"};
  for (const char* key : kIdentifying)
    if (participant.contains(key)) participant[key] = nullptr;
}

json AuditJson(const std::vector<store::AuditRow>& rows) {
  json out = json::array();
  for (const store::AuditRow& r : rows)
    out.push_back({{"id", r.id},
                   {"at", r.at},
                   {"actor", r.actor},
                   {"action", r.action},
                   {"study", r.study_id ? json(*r.study_id) : json(nullptr)},
                   {"detail", r.detail},
                   {"address", r.address}});
  return out;
}

// What a dashboard reply holds, for what a viewer may not see of it.
enum class DashboardHolds { kParticipantList, kParticipant, kAggregates };

// The dashboard's data, for a viewer without the participants' identifying fields (of each row
// of a list, of the one participant, or of the summary's excluded participants).
void SendDashboard(const base::StatusOr<json>& data, study::StudyRole role, DashboardHolds holds,
                   Response& res) {
  if (!data.ok()) return SendStatus(res, data.status());
  json out = *data;
  const bool viewer = role == study::StudyRole::kViewer;
  if (viewer && holds == DashboardHolds::kParticipantList)
    for (json& row : out["participants"]) HideIdentifyingFields(row);
  if (viewer && holds == DashboardHolds::kParticipant) HideIdentifyingFields(out);
  if (viewer && holds == DashboardHolds::kAggregates && out.contains("excluded"))
    for (json& row : out["excluded"]) HideIdentifyingFields(row);
  SendJson(res, 200, out);
}

// A study's progress, with the experimenter's role in it.
// A study's progress as an experimenter sees it: with their role and the export's files.
json AdminProgressJson(const study::StudyProgress& progress, const ServedStudy& study,
                       study::StudyRole role) {
  json out = ProgressJson(progress);
  out["role"] = study::ToString(role);
  std::vector<std::string> tables = study.engine->ExportTableNames();
  exporting::InsertWideTableName(tables, study::StoredStepKinds());
  out["export_tables"] = tables;
  return out;
}

void SendProgress(Response& res, ServedStudy& study, study::StudyRole role) {
  auto p = study.engine->Progress();
  if (!p.ok()) return SendStatus(res, p.status());
  SendJson(res, 200, AdminProgressJson(*p, study, role));
}

}  // namespace

// Experimenters: every route checks the admin token (Bearer header) or a login session (cookie);
// with the cookie, routes that change something also check that the request comes from this
// server's own pages (Origin or Referer), so another site cannot make the browser change them.
// A study's routes need a role in it (AdminOfStudy): viewer (the dashboard without identifying
// columns), analyst (the dashboard, exports), owner (open, close, delete, the audit log).
void StudyServer::AdminRoutes() {
  AdminStudyRoutes();
  AdminDeletionRoutes();
  AdminDashboardRoutes();
  AdminDownloadRoutes();
  AdminServerRoutes();
}

// The studies, each one's progress, opening and closing it.
void StudyServer::AdminStudyRoutes() {
  Router& s = router_;
  using study::StudyRole;
  s.Get("/api/admin/studies",
        Guarded([this](const Request&, Response& res, const study::AdminIdentity& who) {
          // Every study the experimenter is a member of, by id.
          json list = json::array();
          for (const auto& study : catalog_.All()) {
            auto role = options_.admin->RoleIn(who, study->id());
            if (!role.ok())
              return SendStatus(res, base::Status::Unavailable(role.status().message()));
            if (!*role) continue;
            auto p = study->engine->Progress();
            if (!p.ok()) return SendStatus(res, p.status());
            list.push_back(AdminProgressJson(*p, *study, **role));
          }
          SendJson(res, 200, list);
        }));
  s.Get(R"(/api/admin/studies/([^/]+))",
        AdminOfStudy(StudyRole::kViewer,
                     [](const Request&, Response& res, ServedStudy& study, const StudyAccess& a) {
                       SendProgress(res, study, a.role);
                     }));
  s.Post(R"(/api/admin/studies/([^/]+)/(open|close))",
         AdminOfStudy(
             StudyRole::kOwner,
             [this](const Request& req, Response& res, ServedStudy& study, const StudyAccess& a) {
               if (RefusedBody(req, res)) return;
               if (base::Status s = study.engine->SetStudyOpen(req.captures[2] == "open"); !s.ok())
                 return SendStatus(res, s);
               Audit(req, a.who.Actor(), req.captures[2], study.id());
               SendProgress(res, study, a.role);
             },
             true));
}

// A study's deletions (owners): one participant, or the preview participants.
void StudyServer::AdminDeletionRoutes() {
  Router& s = router_;
  using study::StudyRole;
  s.Delete(R"(/api/admin/studies/([^/]+)/participants/([^/]+))",
           AdminOfStudy(
               StudyRole::kOwner,
               [this](const Request& req, Response& res, ServedStudy& study, const StudyAccess& a) {
                 const auto id = ParticipantIdOfPath(req.captures[2]);
                 if (!id.ok()) return SendStatus(res, id.status());
                 if (RefusedBody(req, res)) return;
                 if (base::Status s = study.engine->DeleteParticipant(*id); !s.ok())
                   return SendStatus(res, s);
                 Audit(req, a.who.Actor(), "delete_participant", study.id(),
                       "participant " + req.captures[2]);
                 SendJson(res, 200, {{"deleted", true}});
               },
               true));
  // The preview participants, all at once (owners).
  s.Delete(R"(/api/admin/studies/([^/]+)/previews)",
           AdminOfStudy(
               StudyRole::kOwner,
               [this](const Request& req, Response& res, ServedStudy& study, const StudyAccess& a) {
                 if (RefusedBody(req, res)) return;
                 auto deleted = study.engine->DeletePreviews();
                 if (!deleted.ok()) return SendStatus(res, deleted.status());
                 Audit(req, a.who.Actor(), "delete_previews", study.id(),
                       std::to_string(*deleted) + " previews");
                 SendJson(res, 200, {{"deleted", *deleted}});
               },
               true));
}

// The dashboard's data (admin/dashboard.h) and Prolific's approval list.
void StudyServer::AdminDashboardRoutes() {
  Router& s = router_;
  using study::StudyRole;
  s.Get(R"(/api/admin/studies/([^/]+)/participants)",
        AdminOfStudy(StudyRole::kViewer,
                     [](const Request&, Response& res, ServedStudy& study, const StudyAccess& a) {
                       SendDashboard(study.dashboard.Participants(), a.role,
                                     DashboardHolds::kParticipantList, res);
                     }));
  s.Get(R"(/api/admin/studies/([^/]+)/participants/([^/]+))",
        AdminOfStudy(StudyRole::kViewer, [](const Request& req, Response& res, ServedStudy& study,
                                            const StudyAccess& a) {
          const auto id = ParticipantIdOfPath(req.captures[2]);
          if (!id.ok()) return SendStatus(res, id.status());
          SendDashboard(study.dashboard.Participant(*id), a.role, DashboardHolds::kParticipant,
                        res);
        }));
  s.Get(R"(/api/admin/studies/([^/]+)/summary)",
        AdminOfStudy(StudyRole::kViewer, [](const Request&, Response& res, ServedStudy& study,
                                            const StudyAccess& a) {
          SendDashboard(study.dashboard.Summary(), a.role, DashboardHolds::kAggregates, res);
        }));
  // Prolific's bulk approval (analysts and owners): the completed, not excluded participants'
  // Prolific ids, one per line.
  s.Get(R"(/api/admin/studies/([^/]+)/prolific_approvals\.csv)",
        AdminOfStudy(StudyRole::kAnalyst, [this](const Request& req, Response& res,
                                                 ServedStudy& served, const StudyAccess& a) {
          auto ids = served.dashboard.ProlificApprovals();
          if (!ids.ok()) return SendStatus(res, ids.status());
          Audit(req, a.who.Actor(), "download", served.id(), "prolific_approvals.csv");
          std::string text;
          for (const std::string& id : *ids) text += exporting::NeutralisedText(id) + "\r\n";
          res.SetHeader("Cache-Control", "no-store");
          res.SetHeader("Content-Disposition",
                        "attachment; filename=\"" + served.id() + "_prolific_approvals.csv\"");
          res.SetContent(text, "text/csv; charset=utf-8");
        }));
}

void StudyServer::AdminDownloadRoutes() {
  Router& s = router_;
  using study::StudyRole;
  // Downloads (analysts and owners): export.json, export/<table>.csv (?bom=1 for Excel), and
  // the data dictionary, export/codebook.md and export/dataset_description.json.
  s.Get(
      R"(/api/admin/studies/([^/]+)/export(\.json|/([a-z_]+)\.csv|/codebook\.md|/dataset_description\.json))",
      AdminOfStudy(StudyRole::kAnalyst, [this](const Request& req, Response& res,
                                               ServedStudy& served, const StudyAccess& a) {
        auto tables = served.engine->ExportTables();
        if (!tables.ok()) return SendStatus(res, tables.status());
        exporting::InsertWideTable(*tables, study::StoredStepKinds());
        const std::string study = served.id();
        res.SetHeader("Cache-Control", "no-store");
        if (req.captures[2] == ".json") {
          Audit(req, a.who.Actor(), "export", study, "export.json");
          res.SetHeader("Content-Disposition", "attachment; filename=\"" + study + ".json\"");
          res.SetContent(exporting::TablesJson(*tables).dump(2), "application/json");
          return;
        }
        if (req.captures[2] == "/codebook.md") {
          Audit(req, a.who.Actor(), "download", study, "codebook.md");
          res.SetHeader("Content-Disposition",
                        "attachment; filename=\"" + study + "_codebook.md\"");
          res.SetContent(
              exporting::CodebookMarkdown(
                  *tables, [&](const std::string& table) { return study + "_" + table + ".csv"; },
                  study::StoredStepKinds()),
              "text/markdown; charset=utf-8");
          return;
        }
        if (req.captures[2] == "/dataset_description.json") {
          Audit(req, a.who.Actor(), "download", study, "dataset_description.json");
          res.SetHeader("Content-Disposition", "attachment; filename=\"dataset_description.json\"");
          res.SetContent(exporting::DatasetDescription(*tables).dump(2), "application/json");
          return;
        }
        for (const auto& table : *tables) {
          if (table.name != req.captures[3]) continue;
          Audit(req, a.who.Actor(), "download", study, table.name + ".csv");
          std::ostringstream csv;
          exporting::WriteCsv(table, csv, req.QueryParam("bom") == "1");
          res.SetHeader("Content-Disposition",
                        "attachment; filename=\"" + study + "_" + table.name + ".csv\"");
          res.SetContent(csv.str(), "text/csv; charset=utf-8");
          return;
        }
        SendError(res, 404, "table", "no such table");
      }));
}

// The audit logs, who is signed in, and rereading the studies folder.
void StudyServer::AdminServerRoutes() {
  Router& s = router_;
  using study::StudyRole;
  // The audit log of a study (owners), and of the whole server (superusers): read only; no route
  // writes or changes a row.
  s.Get(R"(/api/admin/studies/([^/]+)/audit(\.csv)?)",
        AdminOfStudy(StudyRole::kOwner, [this](const Request& req, Response& res,
                                               ServedStudy& study, const StudyAccess&) {
          auto rows = options_.admin->AuditLog(study.id());
          if (!rows.ok())
            return SendStatus(res, base::Status::Unavailable(rows.status().message()));
          if (req.captures[2].empty()) return SendJson(res, 200, AuditJson(*rows));
          store::Table table{
              "audit", {"id", "at", "actor", "action", "study", "detail", "address"}, {}};
          for (const store::AuditRow& r : *rows)
            table.rows.push_back({r.id, r.at, r.actor, r.action, study.id(), r.detail, r.address});
          std::ostringstream csv;
          exporting::WriteCsv(table, csv, req.QueryParam("bom") == "1");
          res.SetHeader("Cache-Control", "no-store");
          res.SetHeader("Content-Disposition",
                        "attachment; filename=\"" + study.id() + "_audit.csv\"");
          res.SetContent(csv.str(), "text/csv; charset=utf-8");
        }));
  s.Get("/api/admin/audit",
        Guarded([this](const Request&, Response& res, const study::AdminIdentity& who) {
          if (!who.superuser)
            return SendError(res, 403, "role", "the server's audit log is for superusers");
          auto rows = options_.admin->AuditLog(std::nullopt);
          if (!rows.ok())
            return SendStatus(res, base::Status::Unavailable(rows.status().message()));
          SendJson(res, 200, AuditJson(*rows));
        }));
  // Who is signed in and what they may do beyond a study's routes (the dashboard's header).
  s.Get("/api/admin/me",
        Guarded([this](const Request&, Response& res, const study::AdminIdentity& who) {
          SendJson(res, 200,
                   {{"role", who.superuser ? "superuser" : "experimenter"},
                    {"email", who.account_id ? json(who.email) : json(nullptr)},
                    {"can_reread_studies", who.superuser && options_.reload != nullptr}});
        }));
  // A superuser's action (serve --studies): reread the studies folder.
  s.Post("/api/admin/reload",
         Guarded(
             [this](const Request& req, Response& res, const study::AdminIdentity& who) {
               if (!who.superuser)
                 return SendError(res, 403, "role", "rereading the studies is for superusers");
               if (!options_.reload)
                 return SendError(res, 404, "",
                                  "this server does not serve a studies folder (serve --studies "
                                  "DIR)");
               if (RefusedBody(req, res)) return;
               auto report = options_.reload();
               if (!report.ok()) return SendStatus(res, report.status());
               Audit(req, who.Actor(), "reread_studies", std::nullopt, report->dump());
               SendJson(res, 200, *report);
             },
             true));
}

bool StudyServer::RefusedCredentialRequest(const Request& req, Response& res,
                                           const std::string& address) {
  const size_t question = req.target.find('?');
  const std::string query = question == std::string::npos ? "" : req.target.substr(question + 1);
  for (const char* field : {"token", "password", "email"}) {
    if (!query.empty() && FormField(query, field)) {
      SendError(res, 400, field,
                std::string("send the ") + field +
                    " in the form body (POST, application/x-www-form-urlencoded), never in the "
                    "URL");
      return true;
    }
  }
  if (const long wait = admin_logins_.RetryAfterSeconds(address); wait > 0) {
    SendTooManyRequests(res, "token", "too many failed logins from this address", wait);
    return true;
  }
  return false;
}

void StudyServer::AdminPageRoutes() {
  Router& s = router_;
  // The page: the login form until a session's cookie is set, then the study's page. Its
  // requests must carry the page's origin (checked in AdminRoutes), so it sends it: same-origin
  // referrer policy instead of no-referrer (its address holds no secret).
  s.Get("/admin", [this](const Request& req, Response& res) {
    ServeFile(
        req, res,
        options_.web_dir +
            (Admin(req).credential != AdminCredential::kNone ? "/admin.html" : "/admin_login.html"),
        "no-store");
    res.SetHeader("Referrer-Policy", "same-origin");
  });
  // A new session in the cookie, for the experimenters' paths only: the browser never sends it
  // with a participant page.
  auto start_session = [this](const Request& req, Response& res, const study::AdminIdentity& who) {
    auto session = options_.admin->StartSession(who);
    if (!session.ok()) {
      Fail("storage error (admin login): " + session.status().message());
      SendError(res, 503, "", "the login could not be saved right now; try again in a moment");
      return;
    }
    for (const char* path : kAdminCookiePaths)
      res.AddHeader("Set-Cookie", std::string(kAdminCookie) + "=" + *session + "; Path=" + path +
                                      "; HttpOnly; SameSite=Strict; Max-Age=43200" +
                                      (OverTls(req) ? "; Secure" : ""));
    res.SetRedirect("/admin", 303);
  };
  // Login by email and password, or by the admin token; the secret only in the form body (a
  // URL's query string lands in proxy logs), at most admin_login_failures_per_minute failures
  // per address, then a new session in the cookie.
  s.Post("/admin/login", [this, start_session](const Request& req, Response& res) {
    const std::string address = ClientAddress(req);
    if (RefusedCredentialRequest(req, res, address)) return;
    const std::optional<std::string> token = FormField(req.body, "token");
    const std::optional<std::string> email = FormField(req.body, "email");
    const std::optional<std::string> password = FormField(req.body, "password");
    std::optional<study::AdminIdentity> who;
    std::string attempted = "admin token";
    if (options_.admin != nullptr && token && options_.admin->CheckToken(*token)) {
      who = study::AdminIdentity{};
    } else if (options_.admin != nullptr && email && password && !token) {
      attempted = *email;
      auto checked = options_.admin->CheckPassword(*email, *password);
      if (!checked.ok()) {
        Fail("storage error (admin login): " + checked.status().message());
        SendError(res, 503, "", "the login could not be checked right now; try again in a moment");
        return;
      }
      who = *checked;
    }
    if (!who) {
      admin_logins_.Record(address);
      Audit(req, attempted.substr(0, 256), "login_failed", std::nullopt);
      res.SetRedirect("/admin?login=failed", 303);
      return;
    }
    Audit(req, who->Actor(), "login", std::nullopt);
    start_session(req, res, *who);
  });
  // An account's one-time setup link (/admin/setup#<token>, printed by `scalestudy accounts`):
  // the page posts the token and the new password in its body; then the experimenter is logged in.
  s.Get("/admin/setup", [this](const Request& req, Response& res) {
    ServeFile(req, res, options_.web_dir + "/admin_setup.html", "no-store");
    res.SetHeader("Referrer-Policy", "same-origin");
  });
  s.Post("/admin/setup", [this, start_session](const Request& req, Response& res) {
    const std::string address = ClientAddress(req);
    if (RefusedCredentialRequest(req, res, address)) return;
    const std::optional<std::string> token = FormField(req.body, "token");
    const std::optional<std::string> password = FormField(req.body, "password");
    if (options_.admin == nullptr || !token || !password) {
      SendError(res, 400, !token ? "token" : "password", "send the setup token and a password");
      return;
    }
    auto who = options_.admin->CompleteSetup(*token, *password);
    if (!who.ok()) {
      const base::Status& error = who.status();
      if (error.code() == base::StatusCode::kInvalidArgument)
        return res.SetRedirect("/admin/setup?error=password", 303);
      if (error.code() == base::StatusCode::kNotFound) {
        admin_logins_.Record(address);
        Audit(req, "setup link", "setup_failed", std::nullopt, "used, expired or unknown link");
        return res.SetRedirect("/admin/setup?error=link", 303);
      }
      Fail("storage error (account setup): " + error.message());
      SendError(res, 503, "", "the password could not be saved right now; try again in a moment");
      return;
    }
    Audit(req, who->Actor(), "account_setup", std::nullopt, "password set");
    start_session(req, res, *who);
  });
  // Logout revokes the session on the server, not only in this browser.
  s.Post("/admin/logout", [this](const Request& req, Response& res) {
    const std::string cookie = CookieValue(req.Header("Cookie"), kAdminCookie);
    if (!cookie.empty() && options_.admin != nullptr) {
      if (!FromOwnOrigin(req)) {
        SendError(res, 403, "Origin", "log out from the dashboard's own page");
        return;
      }
      if (auto who = options_.admin->Session(cookie))
        Audit(req, who->Actor(), "logout", std::nullopt);
      if (auto ended = options_.admin->EndSession(cookie); !ended.ok())
        Fail("storage error (admin logout): " + ended.message());
    }
    for (const char* path : kAdminCookiePaths)
      res.AddHeader("Set-Cookie", std::string(kAdminCookie) + "=; Path=" + path +
                                      "; HttpOnly; SameSite=Strict; Max-Age=0" +
                                      (OverTls(req) ? "; Secure" : ""));
    res.SetRedirect("/admin", 303);
  });
}

}  // namespace scalestudy::http
