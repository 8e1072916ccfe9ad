#include "http/static_files.h"

#include <fcntl.h>
#include <sys/stat.h>

#include <cstdio>
#include <ctime>

#include "http/byte_range.h"

namespace scalestudy::http {
namespace {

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

}  // namespace

void ServeFile(const Request& req, Response& res, const std::string& path,
               const std::string& cache_control) {
  UniqueFd file(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  struct stat info {};
  if (file.get() < 0 || ::fstat(file.get(), &info) != 0 || !S_ISREG(info.st_mode)) {
    res.status = 404;
    res.SetContent("not found\n", "text/plain");
    return;
  }
  const std::uint64_t size = static_cast<std::uint64_t>(info.st_size);
  char etag[64];
  std::snprintf(
      etag, sizeof(etag), "\"%llx-%llx\"", static_cast<unsigned long long>(size),
      static_cast<unsigned long long>(info.st_mtim.tv_sec * 1000000000LL + info.st_mtim.tv_nsec));
  res.SetHeader("ETag", etag);
  res.SetHeader("Last-Modified", HttpDate(info.st_mtim.tv_sec));
  res.SetHeader("Cache-Control", cache_control);
  res.SetHeader("Accept-Ranges", "bytes");
  if (req.HasHeader("If-None-Match")) {
    const std::string tags = req.Header("If-None-Match");
    if (tags == "*" || tags.find(etag) != std::string::npos) {
      res.status = 304;
      return;
    }
  }
  const std::string range_header = req.Header("Range");
  ByteRange range;
  if (!range_header.empty()) {
    // If-Range with another validator: the file changed, send all of it.
    const std::string if_range = req.Header("If-Range");
    if (if_range.empty() || if_range == etag) range = ParseByteRange(range_header, size);
  }
  if (range.kind == ByteRange::Kind::kUnsatisfiable) {
    res.status = 416;
    res.SetHeader("Content-Range", "bytes */" + std::to_string(size));
    return;
  }
  std::uint64_t first = 0, length = size;
  if (range.kind == ByteRange::Kind::kPartial) {
    first = range.first;
    length = range.last - range.first + 1;
    res.status = 206;
    res.SetHeader("Content-Range", "bytes " + std::to_string(range.first) + "-" +
                                       std::to_string(range.last) + "/" + std::to_string(size));
  } else {
    res.status = 200;
  }
  res.SetHeader("Content-Type", ContentType(path));
  res.file = FileSlice{std::move(file), first, length};
}

bool IsPlainFileName(const std::string& name) {
  if (name.empty() || name[0] == '.') return false;
  for (char c : name)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.')
      return false;
  return true;
}

}  // namespace scalestudy::http
