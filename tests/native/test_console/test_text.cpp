// The small building blocks: checksums against the values Python computes,
// number text round trips, base64, and the JSON checker the other tests
// rely on (it must reject what a host parser would reject).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <string>

#include "console_test_support.h"
#include "wiiarm/base64.h"
#include "wiiarm/crc.h"
#include "wiiarm/number_text.h"
#include "wiiarm/text_out.h"

namespace wiiarm {
namespace {

const uint8_t* u8(const char* s) { return reinterpret_cast<const uint8_t*>(s); }

TEST(Crc, MatchesPythonCheckValues) {
  // zlib.crc32(b"123456789") and binascii.crc_hqx(b"123456789", 0xFFFF)
  EXPECT_EQ(crc::crc32(u8("123456789"), 9), 0xCBF43926u);
  EXPECT_EQ(crc::crc16Ccitt(u8("123456789"), 9), 0x29B1u);
  EXPECT_EQ(crc::crc32(u8(""), 0), 0u);
}

// The table-driven CRC-16 against the bitwise definition, on every byte value
// after every register state that matters (a few seeds) and on long runs.
uint16_t crc16Bitwise(const uint8_t* d, size_t n, uint16_t c) {
  for (size_t i = 0; i < n; ++i) {
    c ^= static_cast<uint16_t>(d[i] << 8);
    for (int k = 0; k < 8; ++k) c = static_cast<uint16_t>((c & 0x8000u) ? (c << 1) ^ 0x1021u : (c << 1));
  }
  return c;
}

TEST(Crc, TableCrc16IsTheBitwiseOne) {
  uint8_t buf[600];
  uint32_t x = 12345;
  for (uint8_t& b : buf) b = static_cast<uint8_t>((x = x * 1103515245u + 12345u) >> 16);
  for (uint16_t seed : {uint16_t(0xFFFF), uint16_t(0), uint16_t(0x8000), uint16_t(0x1234)})
    for (size_t n : {size_t(0), size_t(1), size_t(2), size_t(21), size_t(33), size_t(599)})
      EXPECT_EQ(crc::crc16Ccitt(buf, n, seed), crc16Bitwise(buf, n, seed)) << n << " " << seed;
  for (int b = 0; b < 256; ++b) {
    const uint8_t one = static_cast<uint8_t>(b);
    EXPECT_EQ(crc::crc16Ccitt(&one, 1), crc16Bitwise(&one, 1, 0xFFFF)) << b;
  }
}

TEST(Crc, Chains) {
  EXPECT_EQ(crc::crc32(u8("6789"), 4, crc::crc32(u8("12345"), 5)), 0xCBF43926u);
}

std::string fmt(float v) {
  char b[32];
  formatFloat(v, b, sizeof b);
  return b;
}

TEST(NumberText, ShortestFloatText) {
  EXPECT_EQ(fmt(0.2f), "0.2");
  EXPECT_EQ(fmt(0.05f), "0.05");
  EXPECT_EQ(fmt(100.f), "100");
  EXPECT_EQ(fmt(115200.f), "115200");
  EXPECT_EQ(fmt(-1.5707964f), "-1.5707964");
  EXPECT_EQ(fmt(0.f), "0");
  EXPECT_EQ(fmt(-0.f), "-0");
  EXPECT_EQ(fmt(1e-6f), "1e-6");
  EXPECT_EQ(fmt(3e12f), "3e12");
  EXPECT_EQ(fmt(NAN), "nan");
  EXPECT_EQ(fmt(-INFINITY), "-inf");
}

TEST(NumberText, EveryFormattedFloatReadsBackExactly) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<uint32_t> bits;
  int checked = 0;
  for (int k = 0; k < 200000; ++k) {
    uint32_t b = bits(rng);
    float v;
    std::memcpy(&v, &b, 4);
    if (!std::isfinite(v)) continue;
    char t[32];
    ASSERT_GT(formatFloat(v, t, sizeof t), 0u);
    double back = 0;
    ASSERT_EQ(parseNumber(t, back), NumberParse::kOk) << t;
    ASSERT_EQ(static_cast<float>(back), v) << t;
    ASSERT_LE(std::strlen(t), 15u) << t;
    ++checked;
  }
  EXPECT_GT(checked, 190000);
}

TEST(NumberText, ParseNumberIsStrict) {
  double v = 0;
  EXPECT_EQ(parseNumber("0.25", v), NumberParse::kOk);
  EXPECT_DOUBLE_EQ(v, 0.25);
  EXPECT_EQ(parseNumber("-3e2", v), NumberParse::kOk);
  EXPECT_DOUBLE_EQ(v, -300);
  EXPECT_EQ(parseNumber(".5", v), NumberParse::kOk);
  EXPECT_EQ(parseNumber("5.", v), NumberParse::kOk);
  EXPECT_EQ(parseNumber("1e999", v), NumberParse::kOk);  // finite text, caller's range check refuses
  EXPECT_TRUE(std::isinf(v));
  for (const char* bad : {"", "-", ".", "e5", "1e", "1e+", "0x10", "1.2.3", "12abc", " 1", "1 ", "--1"})
    EXPECT_EQ(parseNumber(bad, v), NumberParse::kSyntax) << bad;
  for (const char* nf : {"nan", "NaN", "-inf", "+Infinity", "INF"})
    EXPECT_EQ(parseNumber(nf, v), NumberParse::kNonFinite) << nf;
}

TEST(NumberText, Integers) {
  int64_t v = 0;
  EXPECT_TRUE(parseInteger("-42", v));
  EXPECT_EQ(v, -42);
  EXPECT_TRUE(parseInteger("+7", v));
  EXPECT_EQ(v, 7);
  for (const char* bad : {"", "1.0", "1e3", "x", "1234567890123456789", "0x1"})
    EXPECT_FALSE(parseInteger(bad, v)) << bad;
  char t[24];
  formatInteger(INT64_MIN, t, sizeof t);
  EXPECT_STREQ(t, "-9223372036854775808");
  formatInteger(0, t, sizeof t);
  EXPECT_STREQ(t, "0");
}

TEST(Base64, RoundTripAndRfcVectors) {
  char out[16];
  EXPECT_EQ(base64Encode(u8("foobar"), 6, out, sizeof out), 8u);
  EXPECT_EQ(std::string(out, 8), "Zm9vYmFy");
  EXPECT_EQ(base64Encode(u8("fo"), 2, out, sizeof out), 4u);
  EXPECT_EQ(std::string(out, 4), "Zm8=");
  std::mt19937 rng(3);
  for (int len = 1; len < 90; ++len) {
    uint8_t in[90], back[90];
    for (int i = 0; i < len; ++i) in[i] = static_cast<uint8_t>(rng());
    char text[128];
    const size_t n = base64Encode(in, len, text, sizeof text);
    ASSERT_EQ(n, base64Size(len));
    ASSERT_EQ(base64Decode(text, n, back, sizeof back), static_cast<size_t>(len));
    ASSERT_EQ(0, std::memcmp(in, back, len));
  }
}

TEST(Base64, RejectsMalformed) {
  uint8_t b[16];
  for (const char* bad : {"Zm9", "Zm9v!", "Z=9v", "Zm==Zm9v", "====", "Zm9v YmFy"})
    EXPECT_EQ(base64Decode(bad, std::strlen(bad), b, sizeof b), 0u) << bad;
  EXPECT_EQ(base64Decode("Zm9vYmFy", 8, b, 5), 0u);  // cap too small
}

TEST(TextOut, FlagsOverflowInsteadOfWritingPastTheEnd) {
  char buf[8];
  std::memset(buf, 'x', sizeof buf);
  TextOut t(buf, 6);
  t.raw("hello world");
  EXPECT_TRUE(t.overflow());
  EXPECT_EQ(buf[6], 'x');
  EXPECT_EQ(buf[7], 'x');
}

TEST(TextOut, JsonStringsAreEscaped) {
  char buf[64];
  TextOut t(buf, sizeof buf);
  t.str("a\"b\\c\x01\x7f\xff");
  EXPECT_STREQ(buf, "\"a\\\"b\\\\c\\u0001\\u007f\\ufffd\"");
  EXPECT_TRUE(test::Json::valid(buf));
}

TEST(TextOut, Utf8TextBecomesItsCodePoints) {
  // An arm title from a UTF-8 arm file (the generator writes its bytes as
  // octal escapes): "Käsi €" and an astral character, as a JSON parser must
  // read them back -- one \u escape per code point, surrogate pairs above U+FFFF.
  char buf[96];
  TextOut t(buf, sizeof buf);
  t.str("K\303\244si \342\202\254 \360\237\246\276");
  EXPECT_STREQ(buf, "\"K\\u00e4si \\u20ac \\ud83e\\uddbe\"");
  EXPECT_TRUE(test::Json::valid(buf));
}

TEST(TextOut, BrokenUtf8IsReplacedNeverMisread) {
  struct Case {
    const char* in;
    const char* out;
  } cases[] = {
      {"\303", "\"\\ufffd\""},                       // truncated at the end
      {"\303x", "\"\\ufffdx\""},                     // continuation missing
      {"\300\200", "\"\\ufffd\\ufffd\""},          // overlong NUL
      {"\355\240\200", "\"\\ufffd\\ufffd\\ufffd\""},  // a surrogate encoded
      {"\364\220\200\200", "\"\\ufffd\\ufffd\\ufffd\\ufffd\""},  // above U+10FFFF
      {"\200", "\"\\ufffd\""},                       // lone continuation byte
  };
  for (const Case& c : cases) {
    char buf[64];
    TextOut t(buf, sizeof buf);
    t.str(c.in);
    EXPECT_STREQ(buf, c.out);
    EXPECT_TRUE(test::Json::valid(buf));
  }
}

TEST(JsonChecker, RejectsWhatAParserRejects) {
  using test::Json;
  EXPECT_TRUE(Json::valid(R"({"a":[1,-2.5e3,true,null,"x"],"b":{}})"));
  for (const char* bad : {"", "{", R"({"a":1,})", "[1,]", "{a:1}", "01", "1.", "nan", R"("\x")", "[1] 2",
                          R"({"a" 1})", "-"})
    EXPECT_FALSE(Json::valid(bad)) << bad;
}

}  // namespace
}  // namespace wiiarm
