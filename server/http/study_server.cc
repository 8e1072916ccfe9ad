#include "http/study_server.h"

#include <httplib.h>
#include <sys/socket.h>
#include <sys/stat.h>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <sstream>

#include "export/table_formats.h"
#include "http/byte_range.h"
#include "http/form_body.h"
#include "study/token.h"

namespace scalestudy::http {
namespace {

using nlohmann::json;

constexpr size_t kChunkBytes = 64 * 1024;

// When the current request started; the worker thread that handles it logs it.
thread_local std::chrono::steady_clock::time_point request_start;

void SendJson(httplib::Response& res, const study::ApiResponse& api) {
  res.status = api.status;
  res.set_header("Cache-Control", "no-store");
  res.set_content(api.body.dump(), "application/json");
}

void SendError(httplib::Response& res, int status, const std::string& field,
               const std::string& message) {
  SendJson(res, {status, {{"error", {{"field", field}, {"message", message}}}}});
}

std::string HttpDate(std::time_t t) {
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buffer[64];
  std::strftime(buffer, sizeof(buffer), "%a, %d %b %Y %H:%M:%S GMT", &tm);
  return buffer;
}

std::string ContentType(const std::string& path) {
  static const std::pair<const char*, const char*> kTypes[] = {
      {".mp4", "video/mp4"},
      {".jpg", "image/jpeg"},
      {".png", "image/png"},
      {".svg", "image/svg+xml"},
      {".html", "text/html; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},
      {".js", "text/javascript; charset=utf-8"},
      {".json", "application/json"},
      {".ico", "image/x-icon"}};
  for (const auto& [extension, type] : kTypes) {
    const std::string e = extension;
    if (path.size() >= e.size() && path.compare(path.size() - e.size(), e.size(), e) == 0)
      return type;
  }
  return "application/octet-stream";
}

// Serves a regular file with ETag / Last-Modified / If-None-Match, Range (206 / 416) and
// Cache-Control, streamed from disk in chunks. `path` must already be known to be allowed.
void ServeFile(const httplib::Request& req, httplib::Response& res, const std::string& path,
               const std::string& cache_control) {
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0 || !S_ISREG(info.st_mode)) {
    res.status = 404;
    res.set_content("not found\n", "text/plain");
    return;
  }
  const std::uint64_t size = static_cast<std::uint64_t>(info.st_size);
  char etag[64];
  std::snprintf(
      etag, sizeof(etag), "\"%llx-%llx\"", static_cast<unsigned long long>(size),
      static_cast<unsigned long long>(info.st_mtim.tv_sec * 1000000000LL + info.st_mtim.tv_nsec));
  res.set_header("ETag", etag);
  res.set_header("Last-Modified", HttpDate(info.st_mtim.tv_sec));
  res.set_header("Cache-Control", cache_control);
  res.set_header("Accept-Ranges", "bytes");
  if (req.has_header("If-None-Match")) {
    const std::string tags = req.get_header_value("If-None-Match");
    if (tags == "*" || tags.find(etag) != std::string::npos) {
      res.status = 304;
      return;
    }
  }
  // We answer ranges ourselves (cpp-httplib 0.11 would slice again): the library must not see
  // them. The Request object is not const where the library made it.
  const std::string range_header = req.get_header_value("Range");
  const_cast<httplib::Request&>(req).ranges.clear();
  ByteRange range;
  if (!range_header.empty()) {
    // If-Range with another validator: the file changed, send all of it.
    const std::string if_range = req.get_header_value("If-Range");
    if (if_range.empty() || if_range == etag) range = ParseByteRange(range_header, size);
  }
  if (range.kind == ByteRange::Kind::kUnsatisfiable) {
    res.status = 416;
    res.set_header("Content-Range", "bytes */" + std::to_string(size));
    return;
  }
  std::uint64_t first = 0, length = size;
  if (range.kind == ByteRange::Kind::kPartial) {
    first = range.first;
    length = range.last - range.first + 1;
    res.status = 206;
    res.set_header("Content-Range", "bytes " + std::to_string(range.first) + "-" +
                                        std::to_string(range.last) + "/" + std::to_string(size));
  } else {
    res.status = 200;
  }
  if (length == 0) {
    res.set_content("", ContentType(path));
    return;
  }
  auto file = std::make_shared<std::ifstream>(path, std::ios::binary);
  if (!*file) {
    res.status = 500;
    res.set_content("cannot read file\n", "text/plain");
    return;
  }
  res.set_content_provider(static_cast<size_t>(length), ContentType(path),
                           [file, first](size_t offset, size_t n, httplib::DataSink& sink) {
                             std::vector<char> buffer(std::min(n, kChunkBytes));
                             file->seekg(static_cast<std::streamoff>(first + offset));
                             file->read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
                             const std::streamsize got = file->gcount();
                             if (got <= 0) return false;
                             return sink.write(buffer.data(), static_cast<size_t>(got));
                           });
}

// A file name of web/ that may be served: letters, digits, '-', '_', '.', no leading dot.
bool IsPlainFileName(const std::string& name) {
  if (name.empty() || name[0] == '.') return false;
  for (char c : name)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.')
      return false;
  return true;
}

// cpp-httplib 0.11 listens with a backlog of 5: a burst of new connections overflows it and the
// kernel drops SYNs, which clients retry only after 1 s. Listening again on the bound socket
// raises the backlog (Linux updates it in place).
class BacklogServer : public httplib::Server {
 public:
  bool RaiseBacklog() { return ::listen(svr_sock_, SOMAXCONN) == 0; }
};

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
      if (study::LooksLikeToken(std::string_view(out).substr(start, end - start)))
        out.replace(start, end - start, "{token}");
    }
  }
  return out;
}

StudyServer::StudyServer(study::StudyEngine& engine, ServerOptions options)
    : engine_(engine), options_(std::move(options)), server_(std::make_unique<BacklogServer>()) {
  const int threads = std::max(1, options_.threads);
  server_->new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  server_->set_payload_max_length(options_.max_body_bytes);
  // A response is written as headers then body: without TCP_NODELAY, Nagle's algorithm holds the
  // body until the client's delayed ACK (40 ms on Linux).
  server_->set_tcp_nodelay(true);
  server_->set_keep_alive_max_count(1000);
  server_->set_keep_alive_timeout(5);
  server_->set_read_timeout(10);
  server_->set_write_timeout(30);
  // On every response. Participant tokens are in page URLs: no Referer may carry them away.
  server_->set_default_headers({{"Content-Security-Policy", kContentSecurityPolicy},
                                {"X-Content-Type-Options", "nosniff"},
                                {"Referrer-Policy", "no-referrer"},
                                {"X-Frame-Options", "DENY"},
                                {"Cross-Origin-Opener-Policy", "same-origin"}});
  Routes();
  AdminRoutes();
}

StudyServer::~StudyServer() = default;

learner::StatusOr<int> StudyServer::Bind(const std::string& host, int port) {
  const int bound =
      port == 0 ? server_->bind_to_any_port(host) : (server_->bind_to_port(host, port) ? port : -1);
  if (bound <= 0)
    return learner::Status::Error("cannot listen on " + host + ":" + std::to_string(port) +
                                  " (in use, or not an address of this machine)");
  if (!static_cast<BacklogServer&>(*server_).RaiseBacklog())
    return learner::Status::Error("cannot raise the listen backlog");
  return bound;
}

void StudyServer::Run() { server_->listen_after_bind(); }

void StudyServer::Stop() { server_->stop(); }

void StudyServer::Routes() {
  httplib::Server& s = *server_;
  const std::string study = engine_.protocol().study_id;

  s.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
    request_start = std::chrono::steady_clock::now();
    using Handled = httplib::Server::HandlerResponse;
    size_t header_bytes = 0;
    for (const auto& [name, value] : req.headers) header_bytes += name.size() + value.size() + 4;
    if (req.headers.size() > kMaxHeaderCount || header_bytes > kMaxHeaderBytes) {
      SendError(res, 431, "headers",
                "at most " + std::to_string(kMaxHeaderCount) + " headers of " +
                    std::to_string(kMaxHeaderBytes) + " bytes in all");
      return Handled::Handled;
    }
    if (req.path.rfind("/api/participants/", 0) == 0) {
      if (const long wait = unknown_tokens_.RetryAfterSeconds(ClientAddress(req)); wait > 0) {
        res.set_header("Retry-After", std::to_string(wait));
        SendError(res, 429, "token",
                  "too many unknown participant links from this address; "
                  "try again in " +
                      std::to_string(wait) + " s");
        return Handled::Handled;
      }
    }
    return Handled::Unhandled;
  });
  if (options_.log) {
    s.set_logger([log = options_.log](const httplib::Request& req, const httplib::Response& res) {
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() -
                                                                  request_start)
                            .count();
      char line[64];
      std::snprintf(line, sizeof(line), " %d %.1f ms", res.status, ms);
      log(req.method + " " + MaskTokens(req.path) + line);
    });
  }
  s.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr) {
    SendError(res, 500, "", "internal error");
  });
  s.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;
    if (req.path.rfind("/api/", 0) == 0) {
      const std::string message = res.status == 413   ? "the request body is too large"
                                  : res.status == 404 ? "no such route"
                                                      : "request rejected";
      res.set_content(json{{"error", {{"field", ""}, {"message", message}}}}.dump(),
                      "application/json");
    } else {
      res.set_content(std::to_string(res.status) + "\n", "text/plain");
    }
  });

  s.Get("/healthz", [](const httplib::Request&, httplib::Response& res) {
    res.set_header("Cache-Control", "no-store");
    res.set_content(R"({"status":"ok"})", "application/json");
  });

  // The JSON API. POST bodies nested too deep are refused before the engine parses them (the
  // body is read after pre-routing, so here).
  auto json_body = [](auto handler) {
    return [handler](const httplib::Request& req, httplib::Response& res) {
      if (!JsonNestingWithin(req.body, kMaxJsonDepth)) {
        SendError(res, 400, "",
                  "JSON nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
        return;
      }
      handler(req, res);
    };
  };
  s.Get(R"(/api/studies/([^/]+))", [this](const httplib::Request& req, httplib::Response& res) {
    SendJson(res, engine_.StudyInfo(req.matches[1].str()));
  });
  s.Post(R"(/api/studies/([^/]+)/participants)",
         json_body([this](const httplib::Request& req, httplib::Response& res) {
           // Each address may register so many per minute: a script cannot fill the cap or the
           // counterbalancing slots.
           if (const long wait = registrations_.Acquire(ClientAddress(req)); wait > 0) {
             res.set_header("Retry-After", std::to_string(wait));
             SendError(res, 429, "",
                       "too many registrations from this address; try again in " +
                           std::to_string(wait) + " s");
             return;
           }
           SendJson(res, engine_.CreateParticipant(req.matches[1].str(), req.body,
                                                   req.get_header_value("User-Agent")));
         }));
  s.Get(R"(/api/participants/([^/]+)/step)",
        [this](const httplib::Request& req, httplib::Response& res) {
          SendParticipantJson(req, res, engine_.GetStep(req.matches[1].str()));
        });
  s.Post(R"(/api/participants/([^/]+)/steps/([^/]+))",
         json_body([this](const httplib::Request& req, httplib::Response& res) {
           SendParticipantJson(
               req, res, engine_.SubmitStep(req.matches[1].str(), req.matches[2].str(), req.body));
         }));

  s.Post(R"(/api/participants/([^/]+)/withdraw)",
         json_body([this](const httplib::Request& req, httplib::Response& res) {
           SendParticipantJson(req, res, engine_.Withdraw(req.matches[1].str(), req.body));
         }));

  // Media: only <id>.mp4 and <id>.jpg of the study's trajectory set.
  s.Get(R"(/media/([^/]+)/([^/]+)\.(mp4|jpg))", [this, study](const httplib::Request& req,
                                                              httplib::Response& res) {
    const std::string id = req.matches[2].str();
    if (req.matches[1].str() != study || engine_.set().IndexOf(id) < 0 || !IsPlainFileName(id)) {
      res.status = 404;
      res.set_content("not found\n", "text/plain");
      return;
    }
    ServeFile(req, res, options_.videos_dir + "/" + id + "." + req.matches[3].str(),
              "public, max-age=86400");
  });

  // Pages: the participant entry link, the participant page, and web/assets.
  auto page = [this](const std::string& file) {
    return [this, file](const httplib::Request& req, httplib::Response& res) {
      ServeFile(req, res, options_.web_dir + "/" + file, "no-cache");
    };
  };
  s.Get("/", [study](const httplib::Request&, httplib::Response& res) {
    res.set_redirect("/s/" + study);
  });
  s.Get(R"(/s/([^/]+))", page("start.html"));
  s.Get(R"(/p/([^/]+))", page("participant.html"));
  // Browsers ask for /favicon.ico whatever the pages link; the pages link the same file.
  s.Get("/favicon.ico", [this](const httplib::Request& req, httplib::Response& res) {
    ServeFile(req, res, options_.web_dir + "/assets/favicon.svg", "no-cache");
  });
  s.Get(R"(/assets/([^/]+))", [this](const httplib::Request& req, httplib::Response& res) {
    const std::string name = req.matches[1].str();
    if (!IsPlainFileName(name)) {
      res.status = 404;
      return;
    }
    ServeFile(req, res, options_.web_dir + "/assets/" + name, "no-cache");
  });
}

std::string StudyServer::ClientAddress(const httplib::Request& req) const {
  if (options_.behind_proxy && req.has_header("X-Forwarded-For")) {
    const std::string forwarded = req.get_header_value("X-Forwarded-For");
    const size_t comma = forwarded.rfind(',');
    std::string last = comma == std::string::npos ? forwarded : forwarded.substr(comma + 1);
    while (!last.empty() && last.front() == ' ') last.erase(0, 1);
    return last;
  }
  return req.remote_addr;
}

void StudyServer::SendParticipantJson(const httplib::Request& req, httplib::Response& res,
                                      const study::ApiResponse& api) {
  if (api.status == 404 && api.body.contains("error") && api.body["error"]["field"] == "token")
    unknown_tokens_.Record(ClientAddress(req));
  SendJson(res, api);
}

StudyServer::AdminCredential StudyServer::Admin(const httplib::Request& req) const {
  if (options_.admin == nullptr) return AdminCredential::kNone;
  const std::string authorization = req.get_header_value("Authorization");
  constexpr std::string_view kBearer = "Bearer ";
  if (authorization.rfind(kBearer, 0) == 0 &&
      options_.admin->CheckToken(std::string_view(authorization).substr(kBearer.size())))
    return AdminCredential::kBearerToken;
  const std::string cookie = CookieValue(req.get_header_value("Cookie"), kAdminCookie);
  if (!cookie.empty() && options_.admin->CheckSession(cookie))
    return AdminCredential::kSessionCookie;
  return AdminCredential::kNone;
}

bool StudyServer::OverTls(const httplib::Request& req) const {
  return options_.behind_proxy && req.get_header_value("X-Forwarded-Proto") == "https";
}

bool StudyServer::FromOwnOrigin(const httplib::Request& req) const {
  const std::string host = req.get_header_value("Host");
  if (host.empty()) return false;
  const std::string own = (OverTls(req) ? "https://" : "http://") + host;
  if (req.has_header("Origin")) return req.get_header_value("Origin") == own;
  // Without Origin, the Referer's scheme://host[:port] part.
  const std::string referer = req.get_header_value("Referer");
  return referer.size() >= own.size() && referer.compare(0, own.size(), own) == 0 &&
         (referer.size() == own.size() || referer[own.size()] == '/');
}

// Experimenters: every route checks the admin token (Bearer header) or a login session (cookie);
// with the cookie, routes that change something also check that the request comes from this
// server's own pages (Origin or Referer), so another site cannot make the browser change them.
void StudyServer::AdminRoutes() {
  httplib::Server& s = *server_;
  auto guarded = [this](auto handler, bool changes = false) {
    return [this, handler, changes](const httplib::Request& req, httplib::Response& res) {
      const AdminCredential credential = Admin(req);
      if (credential == AdminCredential::kNone) {
        SendError(res, 401, "Authorization",
                  "admin token required: Authorization: Bearer <token>, or log in at /admin");
        return;
      }
      if (changes && credential == AdminCredential::kSessionCookie && !FromOwnOrigin(req)) {
        SendError(res, 403, "Origin",
                  "this change must come from the dashboard's own page (the request's Origin "
                  "is not this server's); open /admin here, or use Authorization: Bearer");
        return;
      }
      handler(req, res);
    };
  };
  s.Get("/api/admin/studies", guarded([this](const httplib::Request&, httplib::Response& res) {
          study::ApiResponse study = engine_.AdminStudy(engine_.protocol().study_id);
          SendJson(res, {study.status, nlohmann::json::array({study.body})});
        }));
  s.Get(R"(/api/admin/studies/([^/]+))",
        guarded([this](const httplib::Request& req, httplib::Response& res) {
          SendJson(res, engine_.AdminStudy(req.matches[1].str()));
        }));
  s.Post(R"(/api/admin/studies/([^/]+)/(open|close))",
         guarded(
             [this](const httplib::Request& req, httplib::Response& res) {
               SendJson(res,
                        engine_.SetStudyOpen(req.matches[1].str(), req.matches[2].str() == "open"));
             },
             true));
  s.Delete(R"(/api/admin/studies/([^/]+)/participants/([0-9]{1,18}))",
           guarded(
               [this](const httplib::Request& req, httplib::Response& res) {
                 SendJson(res, engine_.DeleteParticipant(req.matches[1].str(),
                                                         std::stoll(req.matches[2].str())));
               },
               true));
  // The dashboard's data (admin/dashboard.h).
  s.Get(R"(/api/admin/studies/([^/]+)/participants)",
        guarded([this](const httplib::Request& req, httplib::Response& res) {
          SendJson(res, dashboard_.Participants(req.matches[1].str()));
        }));
  s.Get(R"(/api/admin/studies/([^/]+)/participants/([0-9]{1,18}))",
        guarded([this](const httplib::Request& req, httplib::Response& res) {
          SendJson(res,
                   dashboard_.Participant(req.matches[1].str(), std::stoll(req.matches[2].str())));
        }));
  s.Get(R"(/api/admin/studies/([^/]+)/summary)",
        guarded([this](const httplib::Request& req, httplib::Response& res) {
          SendJson(res, dashboard_.Summary(req.matches[1].str()));
        }));
  // Downloads: export.json, or export/<table>.csv (?bom=1 for Excel).
  s.Get(R"(/api/admin/studies/([^/]+)/export(\.json|/([a-z_]+)\.csv))",
        guarded([this](const httplib::Request& req, httplib::Response& res) {
          if (req.matches[1].str() != engine_.protocol().study_id) {
            SendError(res, 404, "study", "no such study");
            return;
          }
          auto tables = engine_.ExportTables();
          if (!tables.ok()) {
            engine_.Log("storage error (export): " + tables.status().message());
            SendError(res, 503, "",
                      "the study's data could not be read right now; the server's log has the "
                      "details");
            return;
          }
          exporting::InsertWideTable(*tables);
          const std::string study = engine_.protocol().study_id;
          res.set_header("Cache-Control", "no-store");
          if (req.matches[2].str() == ".json") {
            res.set_header("Content-Disposition", "attachment; filename=\"" + study + ".json\"");
            res.set_content(exporting::TablesJson(*tables).dump(2), "application/json");
            return;
          }
          for (const auto& table : *tables) {
            if (table.name != req.matches[3].str()) continue;
            std::ostringstream csv;
            exporting::WriteCsv(table, csv, req.get_param_value("bom") == "1");
            res.set_header("Content-Disposition",
                           "attachment; filename=\"" + study + "_" + table.name + ".csv\"");
            res.set_content(csv.str(), "text/csv; charset=utf-8");
            return;
          }
          SendError(res, 404, "table", "no such table");
        }));
  // The page: the login form until a session's cookie is set, then the study's page. Its
  // requests must carry the page's origin (checked above), so it sends it: same-origin referrer
  // policy instead of no-referrer (its address holds no secret).
  s.Get("/admin", [this](const httplib::Request& req, httplib::Response& res) {
    ServeFile(req, res,
              options_.web_dir +
                  (Admin(req) != AdminCredential::kNone ? "/admin.html" : "/admin_login.html"),
              "no-store");
    res.headers.erase("Referrer-Policy");
    res.set_header("Referrer-Policy", "same-origin");
  });
  // Login: the token only in the form body (a URL's query string lands in proxy logs), at most
  // admin_login_failures_per_minute wrong ones per address, then a new session in the cookie.
  s.Post("/admin/login", [this](const httplib::Request& req, httplib::Response& res) {
    if (req.target.find('?') != std::string::npos &&
        FormField(req.target.substr(req.target.find('?') + 1), "token")) {
      SendError(res, 400, "token",
                "send the admin token in the form body (POST, "
                "application/x-www-form-urlencoded), never in the URL");
      return;
    }
    const std::string address = ClientAddress(req);
    if (const long wait = admin_logins_.RetryAfterSeconds(address); wait > 0) {
      res.set_header("Retry-After", std::to_string(wait));
      SendError(res, 429, "token",
                "too many wrong admin tokens from this address; try again in " +
                    std::to_string(wait) + " s");
      return;
    }
    const std::optional<std::string> token = FormField(req.body, "token");
    if (options_.admin == nullptr || !token || !options_.admin->CheckToken(*token)) {
      admin_logins_.Record(address);
      res.set_redirect("/admin?login=failed", 303);
      return;
    }
    auto session = options_.admin->StartSession();
    if (!session.ok()) {
      engine_.Log("storage error (admin login): " + session.status().message());
      SendError(res, 503, "", "the login could not be saved right now; try again in a moment");
      return;
    }
    // Only for the experimenters' paths: the browser never sends it with a participant page.
    for (const char* path : kAdminCookiePaths)
      res.headers.emplace("Set-Cookie", std::string(kAdminCookie) + "=" + *session + "; Path=" +
                                            path + "; HttpOnly; SameSite=Strict; Max-Age=43200" +
                                            (OverTls(req) ? "; Secure" : ""));
    res.set_redirect("/admin", 303);
  });
  // Logout revokes the session on the server, not only in this browser.
  s.Post("/admin/logout", [this](const httplib::Request& req, httplib::Response& res) {
    const std::string cookie = CookieValue(req.get_header_value("Cookie"), kAdminCookie);
    if (!cookie.empty() && options_.admin != nullptr) {
      if (!FromOwnOrigin(req)) {
        SendError(res, 403, "Origin", "log out from the dashboard's own page");
        return;
      }
      if (auto ended = options_.admin->EndSession(cookie); !ended.ok())
        engine_.Log("storage error (admin logout): " + ended.message());
    }
    for (const char* path : kAdminCookiePaths)
      res.headers.emplace("Set-Cookie", std::string(kAdminCookie) + "=; Path=" + path +
                                            "; HttpOnly; SameSite=Strict; Max-Age=0" +
                                            (OverTls(req) ? "; Secure" : ""));
    res.set_redirect("/admin", 303);
  });
}

}  // namespace scalestudy::http
