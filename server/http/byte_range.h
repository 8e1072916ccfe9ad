// HTTP byte ranges (RFC 9110 section 14): one range per request, as browsers send for video.
#ifndef SERVER_HTTP_BYTE_RANGE_H_
#define SERVER_HTTP_BYTE_RANGE_H_

#include <cstdint>
#include <string_view>

namespace scalestudy::http {

struct ByteRange {
  enum class Kind {
    kWhole,          // no Range header, or one we ignore (not bytes, several ranges): send all, 200
    kPartial,        // send [first, last], 206
    kUnsatisfiable,  // 416 with Content-Range: bytes */size
  };
  Kind kind = Kind::kWhole;
  std::uint64_t first = 0, last = 0;  // inclusive, for kPartial
};

// The range `header` asks for in a resource of `size` bytes: "bytes=a-b", "bytes=a-" and the
// suffix form "bytes=-n" (the last n bytes). A range starting at or past the end, or a suffix of
// 0 bytes, is unsatisfiable; a syntactically invalid header is ignored (kWhole), as RFC 9110
// allows. Multiple ranges are answered with the whole resource.
ByteRange ParseByteRange(std::string_view header, std::uint64_t size);

}  // namespace scalestudy::http

#endif  // SERVER_HTTP_BYTE_RANGE_H_
