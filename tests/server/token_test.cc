#include "study/token.h"

#include <gtest/gtest.h>

#include <set>

namespace scalestudy::study {
namespace {

// FIPS 180-2 / NIST test vectors.
TEST(Sha256Test, KnownVectors) {
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  // 55, 56 and 64 bytes: the padding boundaries.
  EXPECT_EQ(Sha256Hex(std::string(55, 'a')),
            "9f4390f8d30c2dd92ec9f095b65e2b9ae9b0a925a5258e241c9f1e910f734318");
  EXPECT_EQ(Sha256Hex(std::string(56, 'a')),
            "b35439a4ac6f0948b6d6f9e3c6af0f5f590ce20f1bde7090ef7970686ec6738a");
  EXPECT_EQ(Sha256Hex(std::string(64, 'a')),
            "ffe054fe7ae0cb6dc65c3af9b61d5209f439851db43d0ba5997337df154668eb");
  EXPECT_EQ(Sha256Hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

// RFC 4231 test cases 1, 2, 6 (key longer than the block) and 7.
TEST(HmacSha256Test, Rfc4231Vectors) {
  EXPECT_EQ(ToHex(HmacSha256(std::string(20, '\x0b'), "Hi There")),
            "b0344c61d8db38535ca8afceaf0bf12b881dc200c9833da726e9376c2e32cff7");
  EXPECT_EQ(ToHex(HmacSha256("Jefe", "what do ya want for nothing?")),
            "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843");
  EXPECT_EQ(ToHex(HmacSha256(std::string(131, '\xaa'),
                             "Test Using Larger Than Block-Size Key - Hash Key First")),
            "60e431591ee0b67f0d8a26aacbf5b77f8e0bc6213728c5140546040f0ee37f54");
  EXPECT_EQ(ToHex(HmacSha256(std::string(131, '\xaa'),
                             "This is a test using a larger than block-size key and a larger "
                             "than block-size data. The key needs to be hashed before being "
                             "used by the HMAC algorithm.")),
            "9b09ffa71b942fcb27635fbcd5b0e944bfdc63644f0713938a7f51535c3a35e2");
}

TEST(TokenTest, DerivedTokensAreStableKeyedAndTokenShaped) {
  const std::string a = DeriveToken("key one", "nonce");
  EXPECT_TRUE(LooksLikeToken(a));
  EXPECT_EQ(a, DeriveToken("key one", "nonce"));
  EXPECT_NE(a, DeriveToken("key two", "nonce"));
  EXPECT_NE(a, DeriveToken("key one", "nonce2"));
}

TEST(TokenTest, UrlSafeUniqueAndRecognised) {
  std::set<std::string> seen;
  for (int i = 0; i < 2000; ++i) {
    const std::string token = GenerateToken().value();
    ASSERT_EQ(token.size(), 32u);  // 192 bits
    ASSERT_TRUE(LooksLikeToken(token)) << token;
    for (char c : token)
      ASSERT_TRUE(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_');
    ASSERT_TRUE(seen.insert(token).second);
  }
  // Every base64url character shows up: the bits are spread over the alphabet.
  std::set<char> characters;
  for (const auto& t : seen) characters.insert(t.begin(), t.end());
  EXPECT_EQ(characters.size(), 64u);
  EXPECT_FALSE(LooksLikeToken(""));
  EXPECT_FALSE(LooksLikeToken(std::string(31, 'a')));
  EXPECT_FALSE(LooksLikeToken(std::string(31, 'a') + "/"));
  EXPECT_FALSE(LooksLikeToken(std::string(31, 'a') + "."));
}

}  // namespace
}  // namespace scalestudy::study
