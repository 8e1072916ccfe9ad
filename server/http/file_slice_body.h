// A Boost.Beast Body for responses whose payload is a FileSlice (message.h): the serializer asks
// for the next chunk only when the socket has taken the last one, so a video is never in memory
// as a whole. Internal to http_server.cc.
#ifndef SERVER_HTTP_FILE_SLICE_BODY_H_
#define SERVER_HTTP_FILE_SLICE_BODY_H_

#include <unistd.h>

#include <algorithm>
#include <boost/asio/buffer.hpp>
#include <boost/beast/core/error.hpp>
#include <boost/beast/http/message.hpp>
#include <boost/optional.hpp>
#include <boost/system/error_code.hpp>
#include <cstdint>
#include <memory>
#include <utility>

#include "http/message.h"

namespace scalestudy::http {

struct FileSliceBody {
  using value_type = FileSlice;
  static constexpr std::size_t kChunkBytes = 32 * 1024;

  static std::uint64_t size(const value_type& body) { return body.length; }

  class writer {
   public:
    using const_buffers_type = boost::asio::const_buffer;

    template <bool isRequest, class Fields>
    writer(const boost::beast::http::header<isRequest, Fields>&, const value_type& body)
        : body_(body) {}

    void init(boost::beast::error_code& ec) { ec = {}; }

    boost::optional<std::pair<const_buffers_type, bool>> get(boost::beast::error_code& ec) {
      ec = {};
      if (sent_ >= body_.length) return boost::none;
      if (!chunk_) chunk_ = std::make_unique<char[]>(kChunkBytes);
      const std::size_t want =
          static_cast<std::size_t>(std::min<std::uint64_t>(kChunkBytes, body_.length - sent_));
      const ssize_t got =
          ::pread(body_.file.get(), chunk_.get(), want, static_cast<off_t>(body_.first + sent_));
      if (got <= 0) {  // the file shrank or cannot be read: the response cannot be completed
        ec = boost::system::errc::make_error_code(boost::system::errc::io_error);
        return boost::none;
      }
      sent_ += static_cast<std::uint64_t>(got);
      return std::make_pair(const_buffers_type(chunk_.get(), static_cast<std::size_t>(got)),
                            sent_ < body_.length);
    }

   private:
    const value_type& body_;
    std::uint64_t sent_ = 0;
    std::unique_ptr<char[]> chunk_;
  };
};

}  // namespace scalestudy::http

#endif  // SERVER_HTTP_FILE_SLICE_BODY_H_
