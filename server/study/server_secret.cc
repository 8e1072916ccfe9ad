#include "study/server_secret.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "study/token.h"

namespace scalestudy::study {

base::StatusOr<std::string> LoadOrCreateSecret(const std::string& path) {
  std::ifstream in(path);
  if (in) {
    std::stringstream text;
    text << in.rdbuf();
    std::string hex = text.str();
    while (!hex.empty() && std::isspace(static_cast<unsigned char>(hex.back()))) hex.pop_back();
    if (hex.size() != 64 || hex.find_first_not_of("0123456789abcdef") != std::string::npos)
      return base::Status::Error(path +
                                 ":1: expected 64 lower-case hex digits (the server "
                                 "secret); restore it from the backup");
    std::string key;
    for (size_t i = 0; i < hex.size(); i += 2)
      key += static_cast<char>(std::stoi(hex.substr(i, 2), nullptr, 16));
    return key;
  }
  std::uint8_t bytes[32];
  if (auto s = RandomBytes(bytes, sizeof(bytes)); !s.ok()) return s;
  // Written whole under a name of this process's, then linked into place: servers starting
  // together on one shared secret file never read half of it, and exactly one key wins.
  const std::string partial = path + ".partial." + std::to_string(::getpid());
  ::unlink(partial.c_str());
  const int fd = ::open(partial.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0600);
  if (fd < 0)
    return base::Status::Error(path + ": cannot create the server secret: " + std::strerror(errno));
  const std::string hex = ToHex(bytes) + "\n";
  const bool written = ::write(fd, hex.data(), hex.size()) == static_cast<ssize_t>(hex.size());
  const bool closed = ::fsync(fd) == 0 && ::close(fd) == 0;
  if (!written || !closed) {
    ::unlink(partial.c_str());
    return base::Status::Error(path + ": cannot write the server secret");
  }
  const bool linked = ::link(partial.c_str(), path.c_str()) == 0;
  const int link_error = errno;
  ::unlink(partial.c_str());
  if (!linked && link_error == EEXIST) return LoadOrCreateSecret(path);  // another server's won
  if (!linked)
    return base::Status::Error(path +
                               ": cannot create the server secret: " + std::strerror(link_error));
  return std::string(reinterpret_cast<const char*>(bytes), sizeof(bytes));
}

}  // namespace scalestudy::study
