// Serving the server's own files (pages, assets, the study's videos and posters) from disk:
// validators, ranges and cache headers; the HTTP layer streams the body (file_slice_body.h).
#ifndef SERVER_HTTP_STATIC_FILES_H_
#define SERVER_HTTP_STATIC_FILES_H_

#include <string>

#include "http/message.h"

namespace scalestudy::http {

// Serves the regular file `path` with ETag / Last-Modified / If-None-Match (304), Range and
// If-Range (206 / 416), Accept-Ranges, `cache_control` and a Content-Type from its extension; a
// missing or non-regular file is a 404. `path` must already be known to be allowed.
void ServeFile(const Request& req, Response& res, const std::string& path,
               const std::string& cache_control);

// A file name that may be served: letters, digits, '-', '_', '.', no leading dot (so no "..",
// no hidden file, no folder).
bool IsPlainFileName(const std::string& name);

}  // namespace scalestudy::http

#endif  // SERVER_HTTP_STATIC_FILES_H_
