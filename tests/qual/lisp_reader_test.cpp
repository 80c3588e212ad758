// Kerr's Lisp fluent files: a correct file, comments, and every kind of
// malformed input, with the file and line in Error::where.
#include "core/qual/lisp_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace verbd {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

Result<std::vector<Episode>> parse(std::string_view text, SymbolTable& t) {
  return parse_kerr_text(text, "f.lisp", "walk", t);
}

// The error of parsing `text`; fails the test when it parses.
Error error_of(std::string_view text) {
  SymbolTable t;
  auto r = parse(text, t);
  EXPECT_FALSE(r.ok()) << "parsed: " << text;
  return r.ok() ? Error{} : r.error();
}

TEST(LispReader, ReadsASmallFileWithComments) {
  const std::string text =
      "; episodes of the class walk\n"            // line 1
      "(0\n"                                      // line 2
      " (\n"                                      // line 3
      "  (\"Motion(wubble,)\" 1 5) ; trailing\n"  // line 4
      "  (\"(x 3)\" 0 2)\n"                       // line 5
      "  (\"Motion(wubble,)\" 7 9)\n"             // line 6
      " )\n"
      ")\n"
      "(ep1 ( ) ) ; an episode without fluents\n"
      "(2 ((\"On(a;b)\" 3 3)))\n"  // ';' inside a string is no comment
      "; the end\n";
  SymbolTable t;
  auto r = parse(text, t);
  ASSERT_TRUE(r.ok()) << r.error().describe();
  ASSERT_EQ(r->size(), 3u);
  const Episode& e = (*r)[0];
  EXPECT_EQ(e.id, "0");
  EXPECT_EQ(e.label, "walk");
  const PropId motion = *t.find("Motion(wubble,)");
  const PropId x3 = *t.find("(x 3)");
  EXPECT_EQ(e.fluents, (std::vector<Fluent>{{motion, 1, 5}, {x3, 0, 2}, {motion, 7, 9}}));
  EXPECT_EQ(e.length, 9);  // the largest end
  EXPECT_EQ((*r)[1].id, "ep1");
  EXPECT_TRUE((*r)[1].fluents.empty());
  EXPECT_EQ((*r)[1].length, 0);
  ASSERT_EQ((*r)[2].fluents.size(), 1u);
  EXPECT_EQ(t.name((*r)[2].fluents[0].prop), "On(a;b)");
  EXPECT_EQ(t.size(), 3u);
}

TEST(LispReader, WindowsLineEndingsAndTabs) {
  SymbolTable t;
  auto r = parse("(0\r\n\t((\"A(a)\"\t1\t2))\r\n)\r\n(1 ((\"A(a)\" 2 1)))", t);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().where, "f.lisp:4");  // \r\n counts one line
  auto ok = parse("(0\r\n\t((\"A(a)\"\t1\t2))\r\n)\r\n", t);
  ASSERT_TRUE(ok.ok()) << ok.error().describe();
  EXPECT_EQ((*ok)[0].fluents, (std::vector<Fluent>{{*t.find("A(a)"), 1, 2}}));
}

TEST(LispReader, EmptyAndCommentOnlyFilesHoldNoEpisode) {
  SymbolTable t;
  auto empty = parse("", t);
  ASSERT_TRUE(empty.ok());
  EXPECT_TRUE(empty->empty());
  auto comments = parse("; nothing\n;; here\n", t);
  ASSERT_TRUE(comments.ok());
  EXPECT_TRUE(comments->empty());
}

TEST(LispReader, TruncatedFile) {
  // The list opened on line 2 is never closed; the file ends on line 4
  // (after the last newline).
  const Error e = error_of("(0\n (\n  (\"A(a)\" 1 2)\n");
  EXPECT_EQ(e.where, "f.lisp:4");
  EXPECT_THAT(e.message, HasSubstr("end of file"));
  EXPECT_THAT(e.message, HasSubstr("line 2"));
  // Cut inside a string: the string starts on line 2.
  const Error s = error_of("(0\n ((\"A(a");
  EXPECT_EQ(s.where, "f.lisp:2");
  EXPECT_THAT(s.message, HasSubstr("unterminated string"));
  // Cut after a fluent's start.
  const Error n = error_of("(0 ((\"A(a)\" 1");
  EXPECT_EQ(n.where, "f.lisp:1");
  EXPECT_THAT(n.message, HasSubstr("end of file"));
}

TEST(LispReader, BadNumbers) {
  const Error letters = error_of("(0\n (\n  (\"A(a)\" 1x 5)))");
  EXPECT_EQ(letters.where, "f.lisp:3");
  EXPECT_THAT(letters.message, HasSubstr("start"));
  EXPECT_THAT(letters.message, HasSubstr("'1x'"));
  EXPECT_THAT(letters.message, HasSubstr("A(a)"));

  const Error end = error_of("(0 ((\"A(a)\" 1\n five)))");
  EXPECT_EQ(end.where, "f.lisp:2");  // the line of the bad number
  EXPECT_THAT(end.message, HasSubstr("end"));
  EXPECT_THAT(end.message, HasSubstr("'five'"));

  for (const char* bad : {"1.5", "0x10", "+3", "99999999999", "--1"}) {
    const Error e = error_of(std::string("(0 ((\"A(a)\" 0 ") + bad + ")))");
    EXPECT_EQ(e.where, "f.lisp:1") << bad;
    EXPECT_THAT(e.message, HasSubstr("non-negative integer")) << bad;
  }
  // A number given as a string.
  EXPECT_THAT(error_of("(0 ((\"A(a)\" \"1\" 2)))").message, HasSubstr("non-negative integer"));
  // A number given as a list.
  EXPECT_THAT(error_of("(0 ((\"A(a)\" (1) 2)))").message, HasSubstr("non-negative integer"));
}

TEST(LispReader, NegativeNumber) {
  const Error e = error_of("(0\n ((\"A(a)\" -3 2)))");
  EXPECT_EQ(e.where, "f.lisp:2");
  EXPECT_THAT(e.message, HasSubstr("non-negative"));
  EXPECT_THAT(e.message, HasSubstr("'-3'"));
}

TEST(LispReader, EndBeforeStart) {
  const Error e = error_of("(0\n (\n  (\"A(a)\" 1 2)\n  (\"B(a)\" 5 3)))");
  EXPECT_EQ(e.where, "f.lisp:4");
  EXPECT_THAT(e.message, HasSubstr("B(a)"));
  EXPECT_THAT(e.message, HasSubstr("before it starts"));
  // end == start is an empty interval: allowed.
  SymbolTable t;
  EXPECT_TRUE(parse("(0 ((\"A(a)\" 3 3)))", t).ok());
}

TEST(LispReader, UnbalancedParentheses) {
  // One ')' too many at the top level, on line 3.
  const Error extra = error_of("(0\n ((\"A(a)\" 1 2)))\n)");
  EXPECT_EQ(extra.where, "f.lisp:3");
  EXPECT_THAT(extra.message, HasSubstr("unbalanced ')'"));
  // One '(' too many.
  const Error missing = error_of("(0\n ((\"A(a)\" 1 2))\n");
  EXPECT_EQ(missing.where, "f.lisp:3");
  EXPECT_THAT(missing.message, HasSubstr("line 1"));
  // Deep nesting is an error, not a stack overflow.
  const Error deep = error_of(std::string(100000, '(') + std::string(100000, ')'));
  EXPECT_EQ(deep.where, "f.lisp:1");
  EXPECT_THAT(deep.message, HasSubstr("nested"));
}

TEST(LispReader, WrongShapes) {
  // Not a list at the top.
  const Error atom = error_of("(0 ())\nfoo");
  EXPECT_EQ(atom.where, "f.lisp:2");
  EXPECT_THAT(atom.message, HasSubstr("expected an episode"));
  EXPECT_THAT(atom.message, HasSubstr("'foo'"));
  // An episode of three items.
  const Error three = error_of("\n(0 () ())");
  EXPECT_EQ(three.where, "f.lisp:2");
  EXPECT_THAT(three.message, HasSubstr("3 items"));
  // An episode whose fluents are not a list; an id that is a list.
  EXPECT_THAT(error_of("(0 5)").message, HasSubstr("expected an episode"));
  EXPECT_THAT(error_of("((0) ())").message, HasSubstr("expected an episode"));
  EXPECT_THAT(error_of("\"ep\"").message, HasSubstr("expected an episode"));
  // A fluent of two items.
  const Error two = error_of("(7 (\n(\"A(a)\" 1 2)\n(\"B(a)\" 1)))");
  EXPECT_EQ(two.where, "f.lisp:3");
  EXPECT_THAT(two.message, HasSubstr("expected a fluent"));
  EXPECT_THAT(two.message, HasSubstr("episode 7"));
  EXPECT_THAT(two.message, HasSubstr("2 items"));
  // A fluent whose name is not a string; a fluent that is an atom.
  EXPECT_THAT(error_of("(0 ((A 1 2)))").message, HasSubstr("expected a fluent"));
  EXPECT_THAT(error_of("(0 (A))").message, HasSubstr("expected a fluent"));
  // An empty proposition name.
  EXPECT_THAT(error_of("(0 ((\"\" 1 2)))").message, HasSubstr("empty proposition"));
}

TEST(LispReader, NoPartialRead) {
  // The first episode is fine, the second broken: the whole read fails and
  // nothing is returned.
  SymbolTable t;
  auto r = parse("(0 ((\"A(a)\" 1 2)))\n(1 ((\"B(a)\" 2 x)))", t);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().where, "f.lisp:2");
}

class LispFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::temp_directory_path() /
          ("verbd_lisp_" + std::to_string(::getpid()) + "_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  void TearDown() override { fs::remove_all(dir); }
  void write(const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
  }
  fs::path dir;
};

TEST_F(LispFiles, ReadFileLabelsByFileName) {
  write("jump-over.lisp", "(3 ((\"Jump(w,)\" 0 4)))\n");
  SymbolTable t;
  auto r = read_kerr_file((dir / "jump-over.lisp").string(), t);
  ASSERT_TRUE(r.ok()) << r.error().describe();
  ASSERT_EQ(r->size(), 1u);
  EXPECT_EQ((*r)[0].label, "jump-over");
  EXPECT_EQ((*r)[0].id, "3");
}

TEST_F(LispFiles, ReadFileErrorsNameTheFile) {
  write("push.lisp", "(0\n ((\"A(a)\" 1 2))\n(1 ((\"A(a)\" 1 -2)))");
  SymbolTable t;
  auto r = read_kerr_file((dir / "push.lisp").string(), t);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().where, "push.lisp:3");
  auto missing = read_kerr_file((dir / "none.lisp").string(), t);
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().where, (dir / "none.lisp").string());
}

TEST_F(LispFiles, ReadDirOneClassPerFileInNameOrder) {
  write("right.lisp", "(0 ((\"R(w)\" 0 2)))\n(1 ((\"R(w)\" 1 3)))");
  write("left.lisp", "(0 ((\"L(w)\" 0 2)))");
  write("notes.txt", "not a class");
  SymbolTable t;
  auto d = read_kerr_dir(dir.string(), t);
  ASSERT_TRUE(d.ok()) << d.error().describe();
  EXPECT_EQ(d->name, dir.filename().string());
  EXPECT_EQ(d->classes, (std::vector<std::string>{"left", "right"}));
  ASSERT_EQ(d->episodes.size(), 3u);
  EXPECT_EQ(d->episodes[0].label, "left");
  EXPECT_EQ(d->episodes[1].label, "right");
  EXPECT_EQ(d->episodes[2].label, "right");
  EXPECT_EQ(d->episodes[2].id, "1");
  // A trailing slash names the same folder.
  auto slash = read_kerr_dir(dir.string() + "/", t);
  ASSERT_TRUE(slash.ok());
  EXPECT_EQ(slash->name, dir.filename().string());
}

TEST_F(LispFiles, ReadDirErrors) {
  SymbolTable t;
  auto none = read_kerr_dir(dir.string(), t);
  ASSERT_FALSE(none.ok());
  EXPECT_THAT(none.error().message, HasSubstr(".lisp"));
  auto missing = read_kerr_dir((dir / "absent").string(), t);
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().where, (dir / "absent").string());
  write("a.lisp", "(0 ((\"A(a)\" 0 2)))");
  write("b.lisp", "(0 ((\"A(a)\" 0 2))");  // truncated
  auto bad = read_kerr_dir(dir.string(), t);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().where, "b.lisp:1");
}

}  // namespace
}  // namespace verbd

namespace verbd {
namespace {

TEST(LispReader, RandomInputNeverCrashes) {
  // Random texts over the reader's alphabet: each is read or rejected with
  // a file:line error; never a crash, never a partial result.
  std::uint64_t x = 99;
  auto next = [&] { return (x = x * 6364136223846793005ull + 1442695040888963407ull) >> 33; };
  const std::string alphabet = "(((())))\"\"  \n;0123-x\\A,";
  for (int rep = 0; rep < 20000; ++rep) {
    std::string text;
    for (std::size_t i = 0, n = next() % 60; i < n; ++i) text += alphabet[next() % alphabet.size()];
    SymbolTable t;
    auto r = parse_kerr_text(text, "f.lisp", "c", t);
    if (r.ok()) {
      for (const auto& e : *r) {
        EXPECT_TRUE(validate_fluents(e.fluents).ok());
        EXPECT_EQ(e.length, trace_length(e.fluents));
      }
    } else {
      EXPECT_EQ(r.error().where.rfind("f.lisp:", 0), 0u) << text;
      EXPECT_FALSE(r.error().message.empty());
    }
  }
  // Mutations of a valid file: one byte changed or the file cut anywhere.
  const std::string good = "(0\n ((\"A(a,)\" 1 5)\n  (\"(x 3)\" 0 2)))\n(1 ((\"B(b)\" 3 4)))\n";
  for (std::size_t cut = 0; cut < good.size(); ++cut) {
    SymbolTable t;
    auto r = parse_kerr_text(good.substr(0, cut), "f.lisp", "c", t);
    // Only the cuts that end between whole episodes read cleanly: the
    // empty prefix (0 episodes), after the first episode's ")))" or its
    // newline (1), and before the final newline (2).
    const std::size_t e1 = good.find(")))\n") + 3;
    const bool clean = cut == 0 || cut == e1 || cut == e1 + 1 || cut == good.size() - 1;
    EXPECT_EQ(r.ok(), clean) << "cut at " << cut;
    if (r.ok()) {
      EXPECT_EQ(r->size(), cut == 0 ? 0u : cut <= e1 + 1 ? 1u : 2u);
    } else {
      EXPECT_EQ(r.error().where.rfind("f.lisp:", 0), 0u);
    }
  }
  for (int rep = 0; rep < 5000; ++rep) {
    std::string text = good;
    text[next() % text.size()] = alphabet[next() % alphabet.size()];
    SymbolTable t;
    auto r = parse_kerr_text(text, "f.lisp", "c", t);
    if (!r.ok()) {
      EXPECT_EQ(r.error().where.rfind("f.lisp:", 0), 0u);
    }
  }
}

TEST(LispReader, InvalidUtf8IsAnErrorNamingTheLine) {
  SymbolTable t;
  auto r = parse("(e1\n ((\"A\xff(x)\" 0 1)))", t);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().where, "f.lisp:2");
  EXPECT_THAT(r.error().message, HasSubstr("not valid UTF-8"));
  EXPECT_TRUE(parse("(e1 ((\"\xC3\x9C" "ber(x)\" 0 1)))", t).ok());
}

}  // namespace
}  // namespace verbd
