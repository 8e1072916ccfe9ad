// The HTTP face of one study: the JSON API (docs/api.md), the participant pages from web/, and
// the study's videos and posters, on cpp-httplib. Routing and HTTP details only; every decision
// about participants is the engine's.
#ifndef SERVER_HTTP_STUDY_SERVER_H_
#define SERVER_HTTP_STUDY_SERVER_H_

#include <functional>
#include <memory>
#include <string>

#include "admin/dashboard.h"
#include "http/request_limits.h"
#include "learner/status.h"
#include "study/admin_auth.h"
#include "study/engine.h"

namespace httplib {
class Server;
struct Request;
struct Response;
}  // namespace httplib

namespace scalestudy::http {

struct ServerOptions {
  std::string web_dir;     // the pages and assets (web/)
  std::string videos_dir;  // the trajectory set's <id>.mp4 and <id>.jpg
  int threads = 256;       // HTTP workers; a keep-alive connection holds one while open
  size_t max_body_bytes = 64 * 1024;
  // One line per request: method, path with tokens masked, status, duration. Null: no log.
  std::function<void(const std::string&)> log;
  // Checks the experimenters' token for /admin and /api/admin/*; null: those routes answer 401.
  const study::AdminAuth* admin = nullptr;
  // Behind a reverse proxy: take the client's address from the last X-Forwarded-For entry (for
  // slowing down link guessing), not the connection's.
  bool behind_proxy = false;
};

class StudyServer {
 public:
  StudyServer(study::StudyEngine& engine, ServerOptions options);
  ~StudyServer();

  // Binds to host:port (port 0: an ephemeral port) and returns the port, or an error.
  learner::StatusOr<int> Bind(const std::string& host, int port);
  // Serves until Stop() (from any thread). Returns when every worker has finished.
  void Run();
  void Stop();

 private:
  void Routes();
  void AdminRoutes();
  bool IsAdmin(const httplib::Request& req) const;
  std::string ClientAddress(const httplib::Request& req) const;
  // Sends a participant route's answer, counting unknown-token answers against the address.
  void SendParticipantJson(const httplib::Request& req, httplib::Response& res,
                           const study::ApiResponse& api);

  study::StudyEngine& engine_;
  admin::Dashboard dashboard_{engine_};
  UnknownTokenLimiter unknown_tokens_;
  ServerOptions options_;
  std::unique_ptr<httplib::Server> server_;
};

// The request path as logged: participant tokens replaced by "{token}".
std::string MaskTokens(const std::string& path);

}  // namespace scalestudy::http

#endif  // SERVER_HTTP_STUDY_SERVER_H_
