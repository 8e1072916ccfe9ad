// A small W3C WebDriver client for browser tests: starts Debian's chromedriver on a free loopback
// port with headless Chromium and speaks the protocol's JSON over cpp-httplib.
#ifndef TESTS_WEB_WEBDRIVER_H_
#define TESTS_WEB_WEBDRIVER_H_

#include <httplib.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace scalestudy::testing {

class WebDriver {
 public:
  static constexpr char kChromium[] = "/usr/bin/chromium";
  static constexpr char kChromedriver[] = "/usr/bin/chromedriver";

  // How long one WebDriver command (including the browser's start) may take.
  static constexpr int kPatienceSeconds = 120;

  static bool Available() {
    return ::access(kChromium, X_OK) == 0 && ::access(kChromedriver, X_OK) == 0;
  }

  WebDriver() : port_(FreePort()) {
    const std::string port_arg = "--port=" + std::to_string(port_);
    char* argv[] = {const_cast<char*>(kChromedriver), const_cast<char*>(port_arg.c_str()),
                    const_cast<char*>("--log-level=SEVERE"), nullptr};
    if (posix_spawn(&pid_, kChromedriver, nullptr, nullptr, argv, environ) != 0)
      throw std::runtime_error("cannot start chromedriver");
    client_ = std::make_unique<httplib::Client>("127.0.0.1", port_);
    client_->set_read_timeout(kPatienceSeconds);
    // Ready when /status answers, however long a busy machine takes; an exit is a failure.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(kPatienceSeconds);
    while (true) {
      if (auto r = client_->Get("/status"); r && r->status == 200) break;
      if (::waitpid(pid_, nullptr, WNOHANG) == pid_) {
        pid_ = 0;
        throw std::runtime_error("chromedriver exited at start");
      }
      if (std::chrono::steady_clock::now() > deadline)
        throw std::runtime_error("chromedriver did not answer /status");
      std::this_thread::sleep_for(std::chrono::milliseconds(25));
    }
    const nlohmann::json capabilities = {
        {"capabilities",
         {{"alwaysMatch",
           {{"browserName", "chrome"},
            {"goog:chromeOptions",
             {{"binary", kChromium},
              {"args",
               {"--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--window-size=1280,900", "--autoplay-policy=no-user-gesture-required",
                "--mute-audio"}}}}}}}}};
    const nlohmann::json session = Send("POST", "/session", capabilities);
    session_ = "/session/" + session["sessionId"].get<std::string>();
  }

  ~WebDriver() {
    if (!session_.empty()) client_->Delete(session_);
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      ::waitpid(pid_, nullptr, 0);
    }
  }

  // Runs `source` in every document this session opens, before the page's own scripts (the
  // DevTools command Page.addScriptToEvaluateOnNewDocument, through chromedriver).
  void AddScriptOnNewDocument(const std::string& source) {
    Cdp("Page.addScriptToEvaluateOnNewDocument", {{"source", source}});
  }
  // The page's viewport exactly `width` x `height` CSS pixels, as a device would give it (the
  // window's own size includes the browser's frame); `phone`: a mobile device with touch.
  void EmulateViewport(int width, int height, bool phone) {
    Cdp("Emulation.setDeviceMetricsOverride",
        {{"width", width}, {"height", height}, {"deviceScaleFactor", 1}, {"mobile", phone}});
    Cdp("Emulation.setTouchEmulationEnabled", {{"enabled", phone}, {"maxTouchPoints", 5}});
  }
  // A DevTools command, through chromedriver.
  nlohmann::json Cdp(const std::string& command, const nlohmann::json& params) {
    return Send("POST", session_ + "/goog/cdp/execute", {{"cmd", command}, {"params", params}});
  }

  void Navigate(const std::string& url) { Send("POST", session_ + "/url", {{"url", url}}); }
  void Refresh() { Send("POST", session_ + "/refresh", nlohmann::json::object()); }
  void Back() { Send("POST", session_ + "/back", nlohmann::json::object()); }
  void Forward() { Send("POST", session_ + "/forward", nlohmann::json::object()); }
  void AcceptAlert() { Send("POST", session_ + "/alert/accept", nlohmann::json::object()); }
  void DismissAlert() { Send("POST", session_ + "/alert/dismiss", nlohmann::json::object()); }
  void SetWindowSize(int width, int height) {
    Send("POST", session_ + "/window/rect", {{"width", width}, {"height", height}});
  }

  // Runs `script` (a function body; arguments in `arguments`) in the page and returns its value.
  nlohmann::json Execute(const std::string& script, nlohmann::json args = nlohmann::json::array()) {
    return Send("POST", session_ + "/execute/sync", {{"script", script}, {"args", args}});
  }
  // Runs `script` asynchronously: it ends by calling arguments[arguments.length - 1](value), whose
  // value is returned (WebDriver's script timeout: 30 s).
  nlohmann::json ExecuteAsync(const std::string& script) {
    return Send("POST", session_ + "/execute/async",
                {{"script", script}, {"args", nlohmann::json::array()}});
  }
  // The first element matching `css` (throws if none).
  std::string Find(const std::string& css) {
    const nlohmann::json found =
        Send("POST", session_ + "/element", {{"using", "css selector"}, {"value", css}});
    return found.begin().value().get<std::string>();
  }
  // Clicks the first element matching `css`. A page that re-renders itself (the dashboard polls)
  // may replace the element between finding and clicking it: then it is found again.
  void Click(const std::string& css) {
    for (int attempt = 0;; ++attempt) {
      try {
        Send("POST", session_ + "/element/" + Find(css) + "/click", nlohmann::json::object());
        return;
      } catch (const std::runtime_error& e) {
        if (attempt == 4 ||
            std::string(e.what()).find("stale element reference") == std::string::npos)
          throw;
      }
    }
  }
  // Two clicks on the first element matching `css`, `gap_ms` apart, with the pointer as a user's
  // (W3C actions: press, release, pause, press, release).
  void DoubleClick(const std::string& css, int gap_ms) {
    PointerAt(css, 0, 0,
              {{{"type", "pointerDown"}, {"button", 0}},
               {{"type", "pointerUp"}, {"button", 0}},
               {{"type", "pause"}, {"duration", gap_ms}},
               {{"type", "pointerDown"}, {"button", 0}},
               {{"type", "pointerUp"}, {"button", 0}}});
  }
  // A click `dx`, `dy` CSS pixels from the centre of the first element matching `css` (a
  // slider's end, as a finger or a mouse reaches it).
  void ClickAt(const std::string& css, int dx, int dy) {
    PointerAt(css, dx, dy,
              {{{"type", "pointerDown"}, {"button", 0}}, {{"type", "pointerUp"}, {"button", 0}}});
  }
  // The mouse moved to `dx`, `dy` from the centre of the first element matching `css`, then
  // `then` (W3C pointer actions), released afterwards.
  void PointerAt(const std::string& css, int dx, int dy, nlohmann::json then) {
    const nlohmann::json origin = {{"element-6066-11e4-a52e-4f735466cecf", Find(css)}};
    nlohmann::json move = nlohmann::json::object();
    move["type"] = "pointerMove";
    move["duration"] = 0;
    move["origin"] = origin;
    move["x"] = dx;
    move["y"] = dy;
    then.insert(then.begin(), move);
    Send("POST", session_ + "/actions",
         {{"actions",
           {{{"type", "pointer"},
             {"id", "mouse"},
             {"parameters", {{"pointerType", "mouse"}}},
             {"actions", then}}}}});
    Send("DELETE", session_ + "/actions");
  }
  // Key presses to whatever has the focus, as a keyboard sends them: each of `keys` (WebDriver
  // key codes: "\ue004" Tab, "\ue007" Enter, "\ue00d" Space, "\ue012".."\ue015" arrows) down and
  // up in turn; with `shift`, Shift held throughout.
  void PressKeys(const std::vector<std::string>& keys, bool shift = false) {
    nlohmann::json actions = nlohmann::json::array();
    if (shift) actions.push_back({{"type", "keyDown"}, {"value", "\ue008"}});
    for (const std::string& key : keys) {
      actions.push_back({{"type", "keyDown"}, {"value", key}});
      actions.push_back({{"type", "keyUp"}, {"value", key}});
    }
    if (shift) actions.push_back({{"type", "keyUp"}, {"value", "\ue008"}});
    Send("POST", session_ + "/actions",
         {{"actions", {{{"type", "key"}, {"id", "keyboard"}, {"actions", actions}}}}});
    Send("DELETE", session_ + "/actions");
  }
  void Type(const std::string& css, const std::string& keys) {
    Send("POST", session_ + "/element/" + Find(css) + "/value", {{"text", keys}});
  }
  // A PNG of the viewport, written to `path`.
  void Screenshot(const std::string& path) {
    const std::string png = Base64Decode(Send("GET", session_ + "/screenshot").get<std::string>());
    std::ofstream(path, std::ios::binary) << png;
  }

  // Polls `condition` (a script returning a boolean) until it is true or `seconds` pass.
  bool WaitFor(const std::string& condition, double seconds = 20) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < deadline) {
      if (Execute(condition) == true) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
  }

 private:
  nlohmann::json Send(const std::string& method, const std::string& path,
                      const nlohmann::json& body = nullptr) {
    httplib::Result r = method == "GET"    ? client_->Get(path)
                        : method == "POST" ? client_->Post(path, body.dump(), "application/json")
                                           : client_->Delete(path);
    if (!r) throw std::runtime_error("webdriver " + path + ": no response");
    const nlohmann::json reply = nlohmann::json::parse(r->body, nullptr, false);
    if (r->status != 200 || reply.is_discarded())
      throw std::runtime_error("webdriver " + path + ": " + std::to_string(r->status) + " " +
                               r->body);
    return reply["value"];
  }

  static int FreePort() {
    const int s = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(s, reinterpret_cast<sockaddr*>(&address), sizeof(address));
    socklen_t length = sizeof(address);
    ::getsockname(s, reinterpret_cast<sockaddr*>(&address), &length);
    ::close(s);
    return ntohs(address.sin_port);
  }

  static std::string Base64Decode(const std::string& text) {
    static const std::string kAlphabet =
        "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    std::uint32_t buffer = 0;
    int bits = 0;
    for (char c : text) {
      const size_t v = kAlphabet.find(c);
      if (v == std::string::npos) continue;  // padding, new lines
      buffer = (buffer << 6) | static_cast<std::uint32_t>(v);
      bits += 6;
      if (bits >= 8) {
        bits -= 8;
        out += static_cast<char>((buffer >> bits) & 0xff);
      }
    }
    return out;
  }

  int port_;
  pid_t pid_ = 0;
  std::unique_ptr<httplib::Client> client_;
  std::string session_;
};

}  // namespace scalestudy::testing

#endif  // TESTS_WEB_WEBDRIVER_H_
