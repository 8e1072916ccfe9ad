// The HTTP face of one study: the JSON API (docs/api.md), the participant pages from web/, and
// the study's videos and posters, as routes (router.h) on the event-driven server
// (http_server.h). Routing and HTTP details only; every decision about participants is the
// engine's.
#ifndef SERVER_HTTP_STUDY_SERVER_H_
#define SERVER_HTTP_STUDY_SERVER_H_

#include <chrono>
#include <functional>
#include <memory>
#include <string>

#include "admin/dashboard.h"
#include "base/status.h"
#include "http/http_server.h"
#include "http/message.h"
#include "http/request_limits.h"
#include "http/router.h"
#include "study/admin_auth.h"
#include "study/engine.h"

namespace scalestudy::http {

struct ServerOptions {
  std::string web_dir;     // the pages and assets (web/)
  std::string videos_dir;  // the trajectory set's <id>.mp4 and <id>.jpg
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
};

class StudyServer {
 public:
  StudyServer(study::StudyEngine& engine, ServerOptions options);
  ~StudyServer();

  // Binds to host:port (port 0: an ephemeral port) and returns the port, or an error.
  base::StatusOr<int> Bind(const std::string& host, int port);
  // Serves until Stop() (from any thread). Returns when requests in flight are answered (at most
  // 10 s) and every thread has finished.
  void Run();
  void Stop();

 private:
  // How a request proves it comes from an experimenter.
  enum class AdminCredential { kNone, kBearerToken, kSessionCookie };

  void Routes();           // the participants' JSON API and /healthz
  void FileRoutes();       // media, pages and assets
  void AdminRoutes();      // the experimenters' JSON API and downloads
  void AdminPageRoutes();  // the dashboard page, login and logout
  AdminCredential Admin(const Request& req) const;
  std::string ClientAddress(const Request& req) const;
  // https when a proxy (behind_proxy) says the client used TLS, else http.
  bool OverTls(const Request& req) const;
  // Whether the request's Origin (or, without one, its Referer) is this server's own origin:
  // the check against cross-site requests made with the admin cookie.
  bool FromOwnOrigin(const Request& req) const;
  // Sends a participant route's error, counting unknown-token answers against the address.
  void SendParticipantError(const Request& req, Response& res, const base::Status& error);
  // `handler` for routes whose first capture is the study's id: another id is a 404 ("study").
  Handler OfStudy(Handler handler) const;

  study::StudyEngine& engine_;
  ServerOptions options_;
  admin::Dashboard dashboard_{engine_.context()};
  AddressRateLimiter unknown_tokens_{30};
  AddressRateLimiter registrations_{options_.registrations_per_minute};
  AddressRateLimiter admin_logins_{options_.admin_login_failures_per_minute};
  Router router_;
  std::unique_ptr<HttpServer> server_;
};

// The request path as logged: participant tokens replaced by "{token}".
std::string MaskTokens(const std::string& path);

}  // namespace scalestudy::http

#endif  // SERVER_HTTP_STUDY_SERVER_H_
