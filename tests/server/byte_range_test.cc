#include "http/byte_range.h"

#include <gtest/gtest.h>

#include "http/study_server.h"

namespace scalestudy::http {
namespace {

using Kind = ByteRange::Kind;

void ExpectPartial(std::string_view header, std::uint64_t size, std::uint64_t first,
                   std::uint64_t last) {
  const ByteRange r = ParseByteRange(header, size);
  EXPECT_EQ(r.kind, Kind::kPartial) << header;
  EXPECT_EQ(r.first, first) << header;
  EXPECT_EQ(r.last, last) << header;
}

TEST(ByteRangeTest, TheFormsOfRfc9110) {
  ExpectPartial("bytes=0-1", 100, 0, 1);
  ExpectPartial("bytes=10-", 100, 10, 99);
  ExpectPartial("bytes=-30", 100, 70, 99);
  ExpectPartial("bytes=-500", 100, 0, 99);     // a suffix longer than the file: all of it
  ExpectPartial("bytes=90-500", 100, 90, 99);  // the end is clipped
  ExpectPartial(" bytes=5-5 ", 100, 5, 5);
}

TEST(ByteRangeTest, UnsatisfiableAndIgnored) {
  EXPECT_EQ(ParseByteRange("bytes=100-", 100).kind, Kind::kUnsatisfiable);
  EXPECT_EQ(ParseByteRange("bytes=100-200", 100).kind, Kind::kUnsatisfiable);
  EXPECT_EQ(ParseByteRange("bytes=-0", 100).kind, Kind::kUnsatisfiable);
  EXPECT_EQ(ParseByteRange("bytes=0-", 0).kind, Kind::kUnsatisfiable);
  for (const char* ignored :
       {"", "items=0-1", "bytes=5-1", "bytes=a-b", "bytes=0-1,5-6", "bytes=-", "bytes=1"})
    EXPECT_EQ(ParseByteRange(ignored, 100).kind, Kind::kWhole) << ignored;
}

TEST(RequestLogTest, TokensAreMasked) {
  const std::string token = "VdUXLxii9dWR-vE7_IlsxBjz-pQGOK8K";
  EXPECT_EQ(MaskTokens("/api/participants/" + token + "/steps/abc"),
            "/api/participants/{token}/steps/abc");
  EXPECT_EQ(MaskTokens("/p/" + token), "/p/{token}");
  EXPECT_EQ(MaskTokens("/api/studies/demo/participants"), "/api/studies/demo/participants");
  EXPECT_EQ(MaskTokens("/media/demo/d001.mp4"), "/media/demo/d001.mp4");
  // A link pasted with a trailing character is still a link; an admin route's id is not.
  EXPECT_EQ(MaskTokens("/p/" + token + "."), "/p/{token}");
  EXPECT_EQ(MaskTokens("/api/participants/" + token + "x/step"), "/api/participants/{token}/step");
  EXPECT_EQ(MaskTokens("/api/admin/studies/demo/participants/12"),
            "/api/admin/studies/demo/participants/12");
  // Decoded control bytes cannot start a line of their own in the log.
  const char forged[] = "/media/x\n2026 GET /api 200\r\0.mp4";
  EXPECT_EQ(MaskTokens(std::string(forged, sizeof(forged) - 1)),
            "/media/x%0A2026 GET /api 200%0D%00.mp4");
}

}  // namespace
}  // namespace scalestudy::http
