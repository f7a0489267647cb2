#include "description/yaml_reader.hpp"

#include <gtest/gtest.h>

#include <string>

#include "util/error.hpp"

namespace needlebench::description {
namespace {

// The message of the InputError `f` throws.
template <class F>
std::string errorOf(F f) {
  try {
    f();
  } catch (const util::InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError";
  return "";
}

TEST(Utf8, WellFormedTextPasses) {
  EXPECT_EQ(invalidUtf8At(""), std::nullopt);
  EXPECT_EQ(invalidUtf8At("0.2 rad"), std::nullopt);
  EXPECT_EQ(invalidUtf8At("0.2 \xC2\xB1 0.01"), std::nullopt);              // ±
  EXPECT_EQ(invalidUtf8At("\xE2\x80\x93 \xF0\x9F\x98\x80"), std::nullopt);  // – and an emoji
  EXPECT_EQ(invalidUtf8At("\xF4\x8F\xBF\xBF"), std::nullopt);               // U+10FFFF
}

TEST(Utf8, TheFirstBadByteIsFound) {
  EXPECT_EQ(invalidUtf8At("0.2 \xB1 0.01"), 4u);     // a lone continuation byte
  EXPECT_EQ(invalidUtf8At("ab\xC2"), 2u);            // cut short
  EXPECT_EQ(invalidUtf8At("\xC2x"), 0u);             // not followed by a continuation
  EXPECT_EQ(invalidUtf8At("\xC0\x80"), 0u);          // overlong NUL
  EXPECT_EQ(invalidUtf8At("\xE0\x80\xAF"), 0u);      // overlong '/'
  EXPECT_EQ(invalidUtf8At("x\xED\xA0\x80"), 1u);     // a surrogate
  EXPECT_EQ(invalidUtf8At("\xF4\x90\x80\x80"), 0u);  // above U+10FFFF
  EXPECT_EQ(invalidUtf8At("ok\xFF"), 2u);            // never in UTF-8
  EXPECT_EQ(invalidUtf8At("\xC2\xB1\xB1"), 2u);      // after a good character
}

TEST(Section, StringsMustBeUtf8AndNameLineColumnAndKey) {
  const YAML::Node root = YAML::Load("a:\n  label: \"0.2 \xB1 0.01\"\n  ok: \"0.2 \xC2\xB1\"\n");
  const Section s("f.yaml", root["a"], "a", {"label", "ok"});
  std::string out = "unchanged";
  const std::string m = errorOf([&] { s.readString("label", out); });
  EXPECT_EQ(m, "f.yaml:2:10: key 'a.label': not valid UTF-8 (byte 0xB1 at offset 4 of the string)");
  EXPECT_EQ(out, "unchanged");
  ASSERT_TRUE(s.readString("ok", out));
  EXPECT_EQ(out, "0.2 \xC2\xB1");
}

TEST(Section, UnknownAndDuplicateKeys) {
  const YAML::Node root = YAML::Load("a: {x: 1, y: 2}\nb: {x: 1, x: 2}\n");
  EXPECT_EQ(errorOf([&] { Section("f.yaml", root["a"], "a", {"x"}); }),
            "f.yaml:1:11: key 'a.y': unknown key (expected one of: x)");
  EXPECT_NE(
      errorOf([&] { Section("f.yaml", root["b"], "b", {"x"}); }).find("key 'b.x': duplicate key"),
      std::string::npos);
  const Section absent("f.yaml", root["c"], "c", {"x"});
  double v = 7;
  EXPECT_FALSE(absent.readDouble("x", v, Range::any()));
  EXPECT_EQ(v, 7);
}

TEST(Section, TypedReadersCheckTypeAndRange) {
  const YAML::Node root = YAML::Load("d: 0.5\nq: \"0.5\"\ni: 2.5\nb: yes\nl: [1, 9]\nu: -1\n");
  const Section s("f.yaml", root, "", {"d", "q", "i", "b", "l", "u"});
  double d = 0;
  ASSERT_TRUE(s.readDouble("d", d, Range::closed(0, 1), 2.0));
  EXPECT_EQ(d, 1.0);  // scaled after the check
  EXPECT_EQ(errorOf([&] { s.readDouble("d", d, Range::closed(0, 0.1)); }),
            "f.yaml:1:4: key 'd': must be in [0, 0.1], got 0.5");
  EXPECT_NE(errorOf([&] {
              s.readDouble("q", d, Range::any());
            }).find("expected a number, got the string '0.5'"),
            std::string::npos);
  int i = 0;
  EXPECT_NE(errorOf([&] { s.readInt("i", i, 0, 10); }).find("expected an integer, got '2.5'"),
            std::string::npos);
  bool b = false;
  EXPECT_NE(errorOf([&] { s.readBool("b", b); }).find("expected true or false, got 'yes'"),
            std::string::npos);
  std::vector<double> l;
  EXPECT_NE(errorOf([&] {
              s.readNumberList("l", l, Range::closed(0, 5), 1.0);
            }).find("key 'l[1]': must be in [0, 5], got 9"),
            std::string::npos);
  std::uint64_t u = 0;
  EXPECT_NE(errorOf([&] { s.readUint64("u", u); }).find("expected a non-negative integer"),
            std::string::npos);
}

TEST(Range, Text) {
  EXPECT_EQ(Range::positive().text(), "> 0");
  EXPECT_EQ(Range::nonNegative().text(), ">= 0");
  EXPECT_EQ(Range::closed(0.004, 0.03).text(), "in [0.004, 0.03]");
  EXPECT_EQ((Range{0, 1, true, true}).text(), "in (0, 1)");
  EXPECT_TRUE(Range::closed(0, 1).contains(1));
  EXPECT_FALSE(Range::positive().contains(0));
}

TEST(ParseYaml, SyntaxErrorsNameLineAndColumn) {
  EXPECT_NE(errorOf([] { parseYaml("s.yaml", "a: [1, 2\nb: 3\n"); }).find("s.yaml:"),
            std::string::npos);
  EXPECT_EQ(errorOf([] { readText("/nonexistent/x.yaml"); }), "/nonexistent/x.yaml: cannot open");
}

}  // namespace
}  // namespace needlebench::description
