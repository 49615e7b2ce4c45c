#include "aimpath/core/quote.hpp"

#include <gtest/gtest.h>

#include <string>

namespace aimpath {
namespace {

TEST(Quote, PlainTextIsQuotedAsIs) {
  EXPECT_EQ(quote("scan.ply"), "'scan.ply'");
  EXPECT_EQ(quote(""), "''");
  // Valid UTF-8 passes through whole: "µ" is 2 bytes, "€" 3, "𝑥" 4.
  EXPECT_EQ(quote("5 \xc2\xb5m \xe2\x82\xac \xf0\x9d\x91\xa5"), "'5 \xc2\xb5m \xe2\x82\xac \xf0\x9d\x91\xa5'");
}

TEST(Quote, ControlBytesAndInvalidUtf8AreEscaped) {
  EXPECT_EQ(quote("a\xff" "b"), "'a\\xffb'");
  EXPECT_EQ(quote("l1\nl2\tx\r\x01\x7f"), "'l1\\nl2\\tx\\r\\x01\\x7f'");
  EXPECT_EQ(quote("back\\slash"), "'back\\\\slash'");
  // Overlong "/" (C0 AF), a UTF-16 surrogate (ED A0 80), a lone continuation byte and a
  // sequence cut short are not UTF-8.
  EXPECT_EQ(quote("\xc0\xaf"), "'\\xc0\\xaf'");
  EXPECT_EQ(quote("\xed\xa0\x80"), "'\\xed\\xa0\\x80'");
  EXPECT_EQ(quote("\x80"), "'\\x80'");
  EXPECT_EQ(quote("\xe2\x82"), "'\\xe2\\x82'");
}

TEST(Quote, LongTextIsCutAfterAWholeCharacterAndSaysItsSize) {
  const std::string digits(1000000, '9');
  const std::string q = quote(digits);
  EXPECT_EQ(q, "'" + std::string(kQuoteMaxBytes, '9') + "...' (1000000 bytes)");
  // A 2-byte character straddling the cut is left out whole, never split.
  const std::string text = std::string(9, 'a') + "\xc2\xb5" + "zzzz";
  EXPECT_EQ(quote(text, 10), "'aaaaaaaaa...' (15 bytes)");
  EXPECT_EQ(quote(text, 11), "'aaaaaaaaa\xc2\xb5...' (15 bytes)");
}

TEST(Quote, Utf8Validity) {
  EXPECT_TRUE(valid_utf8("plain"));
  EXPECT_TRUE(valid_utf8("\xc2\xb5\xe2\x82\xac\xf0\x9d\x91\xa5"));
  EXPECT_FALSE(valid_utf8("wa\xffist"));
  EXPECT_FALSE(valid_utf8("\xf4\x90\x80\x80"));  // beyond U+10FFFF
}

TEST(Quote, PrintableKeepsAMessageAndEscapesOnlyWhatCannotBePrinted) {
  EXPECT_EQ(printable("scan.ply: line 3: found 'x'"), "scan.ply: line 3: found 'x'");
  EXPECT_EQ(printable("a\\b"), "a\\b");  // a message's own backslashes stay
  EXPECT_EQ(printable("bad \xff\x1b[31m"), "bad \\xff\\x1b[31m");
}

}  // namespace
}  // namespace aimpath
