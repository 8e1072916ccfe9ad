// The HTTP face of the studies of a catalog (study_catalog.h): the JSON API (docs/api.md), the
// participant pages from web/, and each study's videos and posters, as routes (router.h) on the
// event-driven server (http_server.h). Routing and HTTP details only; every decision about
// participants is their study's engine's, and no route of one study reaches another's data.
#ifndef SERVER_HTTP_STUDY_SERVER_H_
#define SERVER_HTTP_STUDY_SERVER_H_

#include <chrono>
#include <functional>
#include <memory>
#include <string>

#include "base/status.h"
#include "http/http_server.h"
#include "http/message.h"
#include "http/request_limits.h"
#include "http/router.h"
#include "http/study_catalog.h"
#include "study/admin_auth.h"
#include "study/engine.h"

namespace scalestudy::http {

struct ServerOptions {
  std::string web_dir;     // the pages and assets (web/)
  std::string videos_dir;  // the one engine's <id>.mp4 and <id>.jpg (with a catalog: per study)
  int io_threads = 0;      // threads of the event loop (0: one per core)
  int threads = 16;        // workers for the routes that use the engine (database, learning)
  size_t max_body_bytes = 64 * 1024;
  // A request's headers and body must arrive within this time of its first byte.
  std::chrono::milliseconds request_deadline{10'000};
  // How long a connection may wait for its next request.
  std::chrono::milliseconds keep_alive_timeout{5'000};
  // Open connections at most; beyond them a new one gets 503.
  int max_connections = 20'000;
  // One line per request: method, path with tokens masked, status, duration. Null: no log.
  std::function<void(const std::string&)> log;
  // The server's own failures (a login that could not be stored, the HTTP layer's notices).
  // Null: the one engine's log (StudyEngine::Log), or none with a catalog.
  std::function<void(const std::string&)> failure_log;
  // POST /api/admin/reload (a superuser's dashboard action; serve --studies): rereads the studies
  // folder and says what changed. Null: the route answers 404.
  std::function<base::StatusOr<nlohmann::json>()> reload;
  // Checks the experimenters' token and login sessions for /admin and /api/admin/*; null: those
  // routes answer 401.
  study::AdminAuth* admin = nullptr;
  // Behind a reverse proxy: take the client's address from the last X-Forwarded-For entry (for
  // the per-address limits), and the scheme from X-Forwarded-Proto (https: the admin cookie is
  // Secure, and the origin checked against Origin is https://<Host>).
  bool behind_proxy = false;
  // New participants one address may register per minute (0: no limit), then 429.
  int registrations_per_minute = 20;
  // Failed admin logins one address may make per minute, then 429 until the minute is over.
  int admin_login_failures_per_minute = 10;
  // Wrong Bearer tokens one address may send per minute, then 429 (the right one too) until the
  // minute is over: the token cannot be guessed at the API either.
  int bearer_failures_per_minute = 10;
};

class StudyServer {
 public:
  // Serves the studies of `catalog`, which must outlive the server.
  StudyServer(StudyCatalog& catalog, ServerOptions options);
  // Serves one study, its media in options.videos_dir.
  StudyServer(study::StudyEngine& engine, ServerOptions options);
  ~StudyServer();

  // Binds to host:port (port 0: an ephemeral port) and returns the port, or an error.
  base::StatusOr<int> Bind(const std::string& host, int port);
  // Serves until Stop() (from any thread). Returns when requests in flight are answered (at most
  // 10 s) and every thread has finished.
  void Run();
  void Stop();

 private:
  // How a request proves it comes from an experimenter, and who they are.
  enum class AdminCredential { kNone, kBearerToken, kSessionCookie };
  struct AdminRequest {
    AdminCredential credential = AdminCredential::kNone;
    study::AdminIdentity who;
  };
  // An experimenter's request about one study: who, and their role in it.
  struct StudyAccess {
    study::AdminIdentity who;
    study::StudyRole role = study::StudyRole::kViewer;
  };
  using AdminHandler = std::function<void(const Request&, Response&, const study::AdminIdentity&)>;
  using AdminStudyHandler =
      std::function<void(const Request&, Response&, ServedStudy&, const StudyAccess&)>;

  void Init();               // the routes and the HTTP server
  void Routes();             // the participants' JSON API and /healthz
  void ParticipantRoutes();  // ... the JSON API itself
  void FileRoutes();         // media, pages and assets
  void AdminRoutes();        // the experimenters' JSON API and downloads
  void AdminStudyRoutes();   // ... its groups, in AdminRoutes' order
  void AdminDeletionRoutes();
  void AdminDashboardRoutes();
  void AdminDownloadRoutes();
  void AdminServerRoutes();
  void AdminPageRoutes();  // the dashboard page, login and logout
  AdminRequest Admin(const Request& req) const;
  // `handler` for an admin route: 401 without a credential; with the session cookie, a route
  // that `changes` something must come from the server's own origin (else 403 "Origin").
  Handler Guarded(AdminHandler handler, bool changes = false) const;
  // `handler` for an admin route of the study of the first capture: 404 ("study") for a study
  // not served or one the experimenter is no member of (as if it did not exist), 403 ("role")
  // when their role is below `needed`.
  Handler AdminOfStudy(study::StudyRole needed, AdminStudyHandler handler,
                       bool changes = false) const;
  // For the login and setup forms: a 400 when a credential field is in the URL (query strings end
  // up in proxy logs), a 429 while `address` has used up its failures; whether it answered.
  bool RefusedCredentialRequest(const Request& req, Response& res, const std::string& address);
  // Appends to the audit log; a failure is logged, not answered.
  void Audit(const Request& req, const std::string& actor, const std::string& action,
             const std::optional<std::string>& study_id, const std::string& detail = "") const;
  std::string ClientAddress(const Request& req) const;
  // https when a proxy (behind_proxy) says the client used TLS, else http.
  bool OverTls(const Request& req) const;
  // Whether the request's Origin (or, without one, its Referer) is this server's own origin:
  // the check against cross-site requests made with the admin cookie.
  bool FromOwnOrigin(const Request& req) const;
  // Sends a participant route's error, counting unknown-token answers against the address.
  void SendParticipantError(const Request& req, Response& res, const base::Status& error);
  // A route's handler given the study it is about.
  using StudyHandler = std::function<void(const Request&, Response&, ServedStudy&)>;
  // `handler` for routes whose first capture is a study's id: an id not served is a 404
  // ("study").
  Handler OfStudy(StudyHandler handler) const;
  // `handler` for routes whose first capture is a participant's link: the link's study, or a
  // 404 ("token") when no study knows it.
  Handler OfParticipant(StudyHandler handler);
  void Fail(const std::string& line) const;

  std::unique_ptr<StudyCatalog> own_catalog_;  // the one engine's (second constructor)
  StudyCatalog& catalog_;
  ServerOptions options_;
  AddressRateLimiter unknown_tokens_{30};
  AddressRateLimiter registrations_{options_.registrations_per_minute};
  AddressRateLimiter admin_logins_{options_.admin_login_failures_per_minute};
  // Wrong Bearer tokens per address (recorded by Guarded, from const routes).
  mutable AddressRateLimiter bearer_failures_{options_.bearer_failures_per_minute};
  Router router_;
  std::unique_ptr<HttpServer> server_;
};

// The request path as logged: every participant link's segment (after /p/ or /participants/,
// whatever its shape; an admin route's numeric id stays) replaced by "{token}", control bytes
// written as %XX.
std::string MaskTokens(const std::string& path);

}  // namespace scalestudy::http

#endif  // SERVER_HTTP_STUDY_SERVER_H_
