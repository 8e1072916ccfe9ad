// `scalestudy serve` as a child process for the reliability tests: started on a fixed port and
// waited for, killed with any signal, restarted. Optionally with a file-size limit (RLIMIT_FSIZE,
// SIGXFSZ ignored) so that writes beyond it fail as on a full disk.
#ifndef TESTS_RELIABILITY_SERVER_PROCESS_H_
#define TESTS_RELIABILITY_SERVER_PROCESS_H_

#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

// clang-format off
#include <httplib.h>
// clang-format on

namespace scalestudy::testing {

// A port that was free a moment ago (the server binds it with SO_REUSEADDR).
inline int FreePort() {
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

class ServerProcess {
 public:
  // `args` follow `scalestudy serve`; stderr goes to `log_path` (appended).
  ServerProcess(std::string binary, std::vector<std::string> args, std::string log_path, int port)
      : binary_(std::move(binary)),
        args_(std::move(args)),
        log_(std::move(log_path)),
        port_(port) {}
  ~ServerProcess() { Kill(SIGKILL); }

  // Starts the server and waits until /healthz answers (false after `seconds`).
  bool Start(long file_size_limit = -1, double seconds = 60) {
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      const int fd = ::open(log_.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0600);
      ::dup2(fd, 2);
      ::dup2(fd, 1);
      if (file_size_limit >= 0) {
        ::signal(SIGXFSZ, SIG_IGN);  // a write past the limit fails with EFBIG instead
        const rlimit limit{static_cast<rlim_t>(file_size_limit),
                           static_cast<rlim_t>(file_size_limit)};
        ::setrlimit(RLIMIT_FSIZE, &limit);
      }
      std::vector<char*> argv = {const_cast<char*>(binary_.c_str()), const_cast<char*>("serve")};
      for (auto& a : args_) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(binary_.c_str(), argv.data());
      ::_exit(127);
    }
    httplib::Client client("127.0.0.1", port_);
    client.set_connection_timeout(0, 200000);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < deadline) {
      if (auto r = client.Get("/healthz"); r && r->status == 200) return true;
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {  // exited: refused to start
        pid_ = -1;
        return false;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
  }

  // Sends `signal` and reaps the process; its exit status (as waitpid gives it), or -1.
  int Kill(int signal) {
    if (pid_ <= 0) return -1;
    ::kill(pid_, signal);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
    return status;
  }

  std::string url() const { return "http://127.0.0.1:" + std::to_string(port_); }
  pid_t pid() const { return pid_; }

 private:
  std::string binary_;
  std::vector<std::string> args_;
  std::string log_;
  int port_;
  pid_t pid_ = -1;
};

}  // namespace scalestudy::testing

#endif  // TESTS_RELIABILITY_SERVER_PROCESS_H_
