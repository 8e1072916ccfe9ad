#include "http/http_server.h"

#include <atomic>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <cstring>
#include <mutex>
#include <optional>
#include <thread>
#include <unordered_map>

#include "http/body_budget.h"
#include "http/file_slice_body.h"

namespace scalestudy::http {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace bhttp = boost::beast::http;
using tcp = net::ip::tcp;
using Clock = std::chrono::steady_clock;

// Not in an anonymous namespace: HttpServer::Impl holds Connections, and a unity build includes
// this file in another (GCC's -Wsubobject-linkage).
namespace connection_detail {
class Connection;
}  // namespace connection_detail
using connection_detail::Connection;

namespace {

// A closed connection may still receive a 413/431 client's bytes: we read and drop them for a
// moment (at most this long and this much) so the client sees our answer instead of a reset.
constexpr auto kLingerTime = std::chrono::seconds(2);
constexpr std::size_t kLingerBytes = 8 * 1024 * 1024;
constexpr std::size_t kDiscardChunk = 16 * 1024;

bool MethodMayHaveBody(std::string_view method) {
  return method == "POST" || method == "PUT" || method == "PATCH";
}

}  // namespace

class HttpServer::Impl {
 public:
  Impl(const Router& router, HttpServerOptions options)
      : router(router),
        options(std::move(options)),
        budget(std::max(this->options.body_memory_bytes, this->options.max_body_bytes)),
        ioc(std::max(1, IoThreads(this->options))),
        acceptor(net::make_strand(ioc)),
        accept_retry(acceptor.get_executor()),
        grace_timer(acceptor.get_executor()) {}

  ~Impl() { destroying = true; }

  static int IoThreads(const HttpServerOptions& options) {
    if (options.io_threads > 0) return options.io_threads;
    return std::max(1u, std::thread::hardware_concurrency());
  }

  base::StatusOr<int> Bind(const std::string& host, int port);
  void Run();
  void Stop(std::chrono::milliseconds grace);
  void Accept();
  void RefuseConnection(tcp::socket socket);
  void Register(const std::shared_ptr<Connection>& connection);
  void Unregister(Connection* connection);
  // Logs `message` unless the same kind was logged in the last minute.
  void Notice(std::atomic<std::int64_t>& last, const std::string& message);

  const Router& router;
  const HttpServerOptions options;
  BodyBudget budget;
  std::atomic<bool> stopping{false};
  std::atomic<bool> destroying{false};
  std::atomic<int> open{0};
  std::atomic<std::int64_t> last_cap_notice{-1'000'000};
  std::atomic<std::int64_t> last_accept_notice{-1'000'000};
  std::mutex connections_mutex;
  std::unordered_map<Connection*, std::weak_ptr<Connection>> connections;
  // Declared after what connections touch when they are destroyed with the io_context.
  net::io_context ioc;
  tcp::acceptor acceptor;
  net::steady_timer accept_retry;
  net::steady_timer grace_timer;
  // Started by Run(), so that no thread exists before it (serve blocks signals first).
  std::optional<net::thread_pool> workers;
};

namespace connection_detail {

// One client connection: wait (idle) for a request's first byte, read its headers and body
// within the request deadline, answer it (on a worker when the route may block), repeat while
// keep-alive allows. Every member is used on the connection's strand only, except `request_`,
// which a worker reads while the connection waits for its answer.
class Connection : public std::enable_shared_from_this<Connection> {
 public:
  Connection(HttpServer::Impl& server, tcp::socket socket)
      : server_(server),
        stream_(std::move(socket)),
        buffer_(server.options.max_header_bytes + 8 * 1024) {
    beast::error_code ec;
    const auto peer = stream_.socket().remote_endpoint(ec);
    if (!ec) remote_address_ = peer.address().to_string();
    stream_.socket().set_option(tcp::no_delay(true), ec);
  }

  ~Connection() {
    ReleaseBudget();
    server_.Unregister(this);
    if (server_.open.fetch_sub(1) == 1 && server_.stopping && !server_.destroying) {
      // The last connection is gone while stopping: Run() need not wait for the grace period.
      net::post(server_.grace_timer.get_executor(),
                [&server = server_] { server.grace_timer.cancel(); });
    }
  }

  void Start() {
    server_.Register(shared_from_this());
    WaitForRequest();
  }

  // For Stop(), from any thread: a connection waiting for a request closes; one busy with a
  // request finishes it first.
  void CloseIfIdleSoon() {
    net::post(stream_.get_executor(), [self = shared_from_this()] {
      if (self->state_ == State::kIdle) self->Close();
    });
  }

 private:
  enum class State { kIdle, kReading, kHandling, kWriting, kClosed };

  void WaitForRequest() {
    state_ = State::kIdle;
    parser_.reset();
    if (server_.stopping) {  // Stop() came while this connection was answering
      beast::error_code ec;
      stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
      return Close();
    }
    if (buffer_.size() > 0) {  // the next request arrived with the last (pipelining)
      BeginRequest();
      return;
    }
    buffer_.shrink_to_fit();  // an idle connection holds no buffer
    stream_.expires_after(server_.options.keep_alive_timeout);
    stream_.async_read_some(net::buffer(&first_byte_, 1),
                            [self = shared_from_this()](beast::error_code ec, std::size_t n) {
                              if (ec || n != 1 || self->state_ == State::kClosed)
                                return self->Close();
                              auto space = self->buffer_.prepare(1);
                              std::memcpy(space.data(), &self->first_byte_, 1);
                              self->buffer_.commit(1);
                              self->BeginRequest();
                            });
  }

  void BeginRequest() {
    state_ = State::kReading;
    started_ = Clock::now();
    deadline_ = started_ + server_.options.request_deadline;
    request_ = Request();
    request_.remote_address = remote_address_;
    parser_.emplace();
    parser_->header_limit(static_cast<std::uint32_t>(server_.options.max_header_bytes));
    parser_->body_limit(server_.options.max_body_bytes);
    stream_.expires_at(deadline_);
    bhttp::async_read_header(
        stream_, buffer_, *parser_,
        [self = shared_from_this()](beast::error_code ec, std::size_t) { self->OnHeader(ec); });
  }

  void OnHeader(beast::error_code ec) {
    if (ec == bhttp::error::header_limit || ec == bhttp::error::buffer_overflow)
      return RefuseHeaders();
    if (ec == bhttp::error::body_limit) return RefuseBody();
    if (ec) return ReadFailed(ec);
    const auto& message = parser_->get();
    std::size_t count = 0;
    for (const auto& field : message) {
      request_.headers.emplace_back(std::string(field.name_string()), std::string(field.value()));
      ++count;
    }
    request_.method = std::string(message.method_string());
    request_.target = std::string(message.target());
    const std::size_t question = request_.target.find('?');
    request_.path = PercentDecode(std::string_view(request_.target).substr(0, question), false);
    if (question != std::string::npos) request_.query = request_.target.substr(question + 1);
    if (count > server_.options.max_header_count) return RefuseHeaders();

    if (parser_->is_done()) {  // no body: neither a length nor chunked
      if (MethodMayHaveBody(request_.method) && !request_.HasHeader("Content-Length"))
        return Refuse(411, "Content-Length",
                      "a " + request_.method + " needs a Content-Length (or chunked encoding)");
      return Dispatch();
    }
    // The body: reserve its memory first (a declared length, or the limit for chunked), then
    // tell a client that waits for it to send (Expect: 100-continue), then read it.
    const auto length = parser_->content_length();
    const std::size_t wanted =
        length ? static_cast<std::size_t>(*length) : server_.options.max_body_bytes;
    server_.budget.Acquire(wanted, [self = shared_from_this(), wanted] {
      net::post(self->stream_.get_executor(), [self, wanted] {
        self->budget_held_ = wanted;
        self->OnBudget();
      });
    });
  }

  void OnBudget() {
    if (state_ == State::kClosed) return ReleaseBudget();
    if (Clock::now() >= deadline_) return Close();
    if (EqualsIgnoringCase(request_.Header("Expect"), "100-continue")) {
      static constexpr char kContinue[] = "HTTP/1.1 100 Continue\r\n\r\n";
      stream_.expires_at(deadline_);
      net::async_write(stream_, net::buffer(kContinue, sizeof(kContinue) - 1),
                       [self = shared_from_this()](beast::error_code ec, std::size_t) {
                         if (ec) return self->Close();
                         self->ReadBody();
                       });
      return;
    }
    ReadBody();
  }

  void ReadBody() {
    stream_.expires_at(deadline_);
    bhttp::async_read(stream_, buffer_, *parser_,
                      [self = shared_from_this()](beast::error_code ec, std::size_t) {
                        if (ec == bhttp::error::body_limit) return self->RefuseBody();
                        if (ec) return self->ReadFailed(ec);
                        self->request_.body = std::move(self->parser_->get().body());
                        self->Dispatch();
                      });
  }

  // A malformed request gets a 400; a timeout, a reset or the client's close ends silently.
  void ReadFailed(beast::error_code ec) {
    if (ec.category() == bhttp::make_error_code(bhttp::error::bad_method).category() &&
        ec != bhttp::error::end_of_stream && ec != bhttp::error::partial_message)
      return Refuse(400, "", "malformed HTTP request");
    Close();
  }

  void RefuseHeaders() {
    Refuse(431, "headers",
           "at most " + std::to_string(server_.options.max_header_count) + " headers of " +
               std::to_string(server_.options.max_header_bytes) +
               " bytes in all, the request line included");
  }
  void RefuseBody() {
    Refuse(413, "",
           "the request body is too large (at most " +
               std::to_string(server_.options.max_body_bytes) + " bytes)");
  }

  // Answers a request that cannot be read on, then closes (after lingering).
  void Refuse(int status, const std::string& field, const std::string& message) {
    close_after_ = true;
    Response response;
    response.status = status;
    response.SetHeader("Cache-Control", "no-store");
    response.SetContent(ErrorBody(field, message), "application/json");
    Reply(std::move(response));
  }

  void Dispatch() {
    state_ = State::kHandling;
    const Router::Route* route = server_.router.Find(request_);
    if (Router::WhereToRun(route) == RunOn::kIoThread) {
      Response response;
      server_.router.Handle(route, request_, response);
      Reply(std::move(response));
      return;
    }
    net::post(*server_.workers, [self = shared_from_this(), route,
                                 work = net::make_work_guard(server_.ioc)]() mutable {
      auto response = std::make_shared<Response>();
      self->server_.router.Handle(route, self->request_, *response);
      net::post(self->stream_.get_executor(),
                [self, response] { self->Reply(std::move(*response)); });
    });
  }

  template <class Body>
  void FillHeader(bhttp::response<Body>& out, const Response& response, bool keep_alive) {
    out.version(parser_ && parser_->is_header_done() ? parser_->get().version() : 11);
    out.result(static_cast<unsigned>(response.status));
    for (const auto& [name, value] : response.headers) out.insert(name, value);
    for (const auto& [name, value] : server_.options.default_headers)
      if (!response.HasHeader(name)) out.insert(name, value);
    out.keep_alive(keep_alive);
  }

  void Reply(Response response) {
    if (state_ == State::kClosed) return;
    state_ = State::kWriting;
    ReleaseBudget();
    request_.body.clear();
    request_.body.shrink_to_fit();
    status_ = response.status;
    const bool client_keeps = parser_ && parser_->is_header_done() && parser_->get().keep_alive();
    keep_alive_ = client_keeps && !close_after_ && !server_.stopping &&
                  ++requests_ < server_.options.max_requests_per_connection;
    const bool head = request_.method == "HEAD";
    const bool bodiless = response.status == 304 || response.status == 204;
    if (response.file && !head && !bodiless) {
      auto out = std::make_shared<Outgoing<FileSliceBody>>();
      FillHeader(out->message, response, keep_alive_);
      out->message.content_length(response.file->length);
      out->message.body() = std::move(*response.file);
      return Write(out);
    }
    auto out = std::make_shared<Outgoing<bhttp::string_body>>();
    FillHeader(out->message, response, keep_alive_);
    if (head) {  // the headers of the GET, without its body
      out->message.content_length(response.file ? response.file->length : response.body.size());
    } else {
      out->message.body() = bodiless ? std::string() : std::move(response.body);
      out->message.prepare_payload();
    }
    Write(out);
  }

  template <class Body>
  struct Outgoing {
    bhttp::response<Body> message;
    std::optional<bhttp::response_serializer<Body>> serializer;
  };

  // Writes chunk by chunk; each must be taken by the client within the write timeout.
  template <class Body>
  void Write(std::shared_ptr<Outgoing<Body>> out) {
    if (!out->serializer) out->serializer.emplace(out->message);
    stream_.expires_after(server_.options.write_timeout);
    bhttp::async_write_some(stream_, *out->serializer,
                            [self = shared_from_this(), out](beast::error_code ec, std::size_t) {
                              if (ec) return self->Close();
                              if (!out->serializer->is_done()) return self->Write(out);
                              self->OnSent();
                            });
  }

  void OnSent() {
    if (server_.options.request_log) {
      const double ms = std::chrono::duration<double, std::milli>(Clock::now() - started_).count();
      server_.options.request_log(request_, status_, ms);
    }
    if (keep_alive_) return WaitForRequest();
    if (close_after_) return Linger();
    beast::error_code ec;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
    Close();
  }

  // After refusing a request mid-read: stop sending, drop what the client still sends for a
  // moment, then close.
  void Linger() {
    state_ = State::kClosed;
    beast::error_code ec;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
    discard_ = std::make_unique<char[]>(kDiscardChunk);
    stream_.expires_after(kLingerTime);
    Discard();
  }
  void Discard() {
    stream_.async_read_some(net::buffer(discard_.get(), kDiscardChunk),
                            [self = shared_from_this()](beast::error_code ec, std::size_t n) {
                              self->discarded_ += n;
                              if (ec || self->discarded_ > kLingerBytes) return self->Close();
                              self->Discard();
                            });
  }

  void Close() {
    state_ = State::kClosed;
    ReleaseBudget();
    beast::error_code ec;
    stream_.socket().close(ec);
  }

  void ReleaseBudget() {
    if (budget_held_ > 0) server_.budget.Release(std::exchange(budget_held_, 0));
  }

  HttpServer::Impl& server_;
  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<bhttp::request_parser<bhttp::string_body>> parser_;
  std::string remote_address_;
  char first_byte_ = 0;
  State state_ = State::kIdle;
  Clock::time_point started_{}, deadline_{};
  Request request_;
  std::size_t budget_held_ = 0;
  int requests_ = 0;
  int status_ = 0;
  bool keep_alive_ = false;
  bool close_after_ = false;
  std::unique_ptr<char[]> discard_;
  std::size_t discarded_ = 0;
};

}  // namespace connection_detail

base::StatusOr<int> HttpServer::Impl::Bind(const std::string& host, int port) {
  const auto fail = [&](const std::string& why) {
    return base::Status::Error("cannot listen on " + host + ":" + std::to_string(port) + " (" +
                               why + ")");
  };
  beast::error_code ec;
  tcp::resolver resolver(ioc);
  const auto endpoints = resolver.resolve(
      host, std::to_string(port), tcp::resolver::passive | tcp::resolver::numeric_service, ec);
  if (ec || endpoints.empty()) return fail("not an address of this machine: " + ec.message());
  const tcp::endpoint endpoint = endpoints.begin()->endpoint();
  acceptor.open(endpoint.protocol(), ec);
  if (!ec) acceptor.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) acceptor.bind(endpoint, ec);
  if (!ec) acceptor.listen(net::socket_base::max_listen_connections, ec);
  if (ec) {
    beast::error_code ignored;
    acceptor.close(ignored);
    return fail(ec == net::error::address_in_use ? "in use" : ec.message());
  }
  return static_cast<int>(acceptor.local_endpoint().port());
}

void HttpServer::Impl::Notice(std::atomic<std::int64_t>& last, const std::string& message) {
  const std::int64_t now_s =
      std::chrono::duration_cast<std::chrono::seconds>(Clock::now().time_since_epoch()).count();
  std::int64_t previous = last.load();
  if (now_s - previous < 60 || !last.compare_exchange_strong(previous, now_s)) return;
  if (options.notice) options.notice(message);
}

void HttpServer::Impl::Accept() {
  acceptor.async_accept(net::make_strand(ioc), [this](beast::error_code ec, tcp::socket socket) {
    if (stopping || !acceptor.is_open()) return;
    if (ec) {  // e.g. out of file descriptors: try again shortly rather than spin
      Notice(last_accept_notice, "cannot accept connections: " + ec.message());
      accept_retry.expires_after(std::chrono::milliseconds(50));
      accept_retry.async_wait([this](beast::error_code wait_error) {
        if (!wait_error && !stopping) Accept();
      });
      return;
    }
    if (open.load() >= options.max_connections) {
      Notice(last_cap_notice, "connection limit reached (" +
                                  std::to_string(options.max_connections) +
                                  " open): new connections get 503");
      RefuseConnection(std::move(socket));
    } else {
      open.fetch_add(1);
      std::make_shared<Connection>(*this, std::move(socket))->Start();
    }
    Accept();
  });
}

void HttpServer::Impl::RefuseConnection(tcp::socket socket) {
  std::string response =
      "HTTP/1.1 503 Service Unavailable\r\nContent-Type: application/json\r\n"
      "Cache-Control: no-store\r\nRetry-After: 5\r\nConnection: close\r\n";
  for (const auto& [name, value] : options.default_headers)
    response += name + ": " + value + "\r\n";
  const std::string body = ErrorBody("", "the server has too many open connections; try again");
  response += "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body;
  auto state =
      std::make_shared<std::pair<tcp::socket, std::string>>(std::move(socket), std::move(response));
  net::async_write(state->first, net::buffer(state->second),
                   [state](beast::error_code, std::size_t) {
                     beast::error_code ec;
                     state->first.shutdown(tcp::socket::shutdown_both, ec);
                     state->first.close(ec);
                   });
}

void HttpServer::Impl::Register(const std::shared_ptr<Connection>& connection) {
  std::lock_guard lock(connections_mutex);
  connections.emplace(connection.get(), connection);
}

void HttpServer::Impl::Unregister(Connection* connection) {
  std::lock_guard lock(connections_mutex);
  connections.erase(connection);
}

void HttpServer::Impl::Run() {
  workers.emplace(static_cast<std::size_t>(std::max(1, options.worker_threads)));
  net::post(acceptor.get_executor(), [this] {
    if (!stopping) Accept();
  });
  std::vector<std::thread> threads;
  for (int i = 1; i < IoThreads(options); ++i) threads.emplace_back([this] { ioc.run(); });
  ioc.run();
  for (auto& thread : threads) thread.join();
  workers->join();
}

void HttpServer::Impl::Stop(std::chrono::milliseconds grace) {
  net::post(acceptor.get_executor(), [this, grace] {
    if (stopping.exchange(true)) return;
    beast::error_code ec;
    acceptor.close(ec);
    accept_retry.cancel();
    if (open.load() > 0) {
      grace_timer.expires_after(grace);
      grace_timer.async_wait([this](beast::error_code wait_error) {
        if (!wait_error) ioc.stop();  // requests still in flight after the grace period
      });
    }
    std::vector<std::shared_ptr<Connection>> live;
    {
      std::lock_guard lock(connections_mutex);
      for (auto& [raw, weak] : connections)
        if (auto connection = weak.lock()) live.push_back(std::move(connection));
    }
    for (auto& connection : live) connection->CloseIfIdleSoon();
  });
}

HttpServer::HttpServer(const Router& router, HttpServerOptions options)
    : impl_(std::make_unique<Impl>(router, std::move(options))) {}

HttpServer::~HttpServer() = default;

base::StatusOr<int> HttpServer::Bind(const std::string& host, int port) {
  return impl_->Bind(host, port);
}

void HttpServer::Run() { impl_->Run(); }

void HttpServer::Stop(std::chrono::milliseconds grace) { impl_->Stop(grace); }

int HttpServer::open_connections() const { return impl_->open.load(); }

}  // namespace scalestudy::http
