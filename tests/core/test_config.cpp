// Config: inherit_from chains (child overrides parent, lists of parents, relative paths), the
// unknown-key and bad-value errors naming key, file and line, command-line overrides, and the
// resolved YAML round-tripping through parse.
#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

#include "core/config.h"
#include "core/fileutil.h"
#include "tests/support/temp_dir.h"

namespace unislam {
namespace {

using test::Contains;
using test::TempDir;

void write(const std::string& path, const std::string& text) { ASSERT_TRUE(write_file_atomic(path, text).ok()); }

TEST(Config, ChildOverridesParentThroughAChain) {
  TempDir dir;
  write(dir.file("base.yaml"), "tracking:\n  iters: 10\n  lr: 0.001\nmapping:\n  every: 5\nname: base\n");
  write(dir.file("mid/replica.yaml"), "inherit_from: ../base.yaml\ntracking:\n  iters: 20\nname: replica\n");
  write(dir.file("mid/scenes/room0.yaml"),
        "inherit_from: ../replica.yaml\nname: room0\nmapping:\n  every: 3\n");
  auto c = Config::load(dir.file("mid/scenes/room0.yaml"));
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(*c->get_int("tracking.iters", 0), 20);       // from mid
  EXPECT_DOUBLE_EQ(*c->get_double("tracking.lr", 0), 0.001);  // from base
  EXPECT_EQ(*c->get_int("mapping.every", 0), 3);         // from the child
  EXPECT_EQ(*c->get_string("name", ""), "room0");
  EXPECT_FALSE(c->has("inherit_from"));
  // Each entry remembers where it was set.
  EXPECT_TRUE(Contains(c->entries().at("tracking.lr").file, "base.yaml"));
  EXPECT_TRUE(Contains(c->entries().at("tracking.iters").file, "replica.yaml"));
  EXPECT_EQ(c->entries().at("tracking.iters").line, 3);
  EXPECT_TRUE(c->check_no_unknown_keys().ok());
}

TEST(Config, ListOfParentsLaterWins) {
  TempDir dir;
  write(dir.file("a.yaml"), "x: 1\ny: 1\nz: 1\n");
  write(dir.file("b.yaml"), "y: 2\nz: 2\n");
  write(dir.file("child.yaml"), "inherit_from: [a.yaml, b.yaml]\nz: 3\n");
  auto c = Config::load(dir.file("child.yaml"));
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(*c->get_int("x", 0), 1);
  EXPECT_EQ(*c->get_int("y", 0), 2);
  EXPECT_EQ(*c->get_int("z", 0), 3);
  // Block-sequence form, and an absolute path.
  write(dir.file("child2.yaml"), "inherit_from:\n  - " + dir.file("b.yaml") + "\n  - a.yaml\n");
  auto c2 = Config::load(dir.file("child2.yaml"));
  ASSERT_TRUE(c2.ok()) << c2.status().message();
  EXPECT_EQ(*c2->get_int("y", 0), 1);
}

TEST(Config, MissingParentAndCycleAreErrors) {
  TempDir dir;
  write(dir.file("child.yaml"), "inherit_from: nowhere.yaml\nx: 1\n");
  auto c = Config::load(dir.file("child.yaml"));
  ASSERT_FALSE(c.ok());
  EXPECT_TRUE(Contains(c.status().message(), "nowhere.yaml"));
  EXPECT_TRUE(Contains(c.status().message(), "child.yaml"));
  write(dir.file("p.yaml"), "inherit_from: q.yaml\n");
  write(dir.file("q.yaml"), "inherit_from: p.yaml\n");
  auto cyc = Config::load(dir.file("p.yaml"));
  ASSERT_FALSE(cyc.ok());
  EXPECT_TRUE(Contains(cyc.status().message(), "cycle"));
  auto missing = Config::load(dir.file("absent.yaml"));
  ASSERT_FALSE(missing.ok());
  EXPECT_TRUE(Contains(missing.status().message(), "absent.yaml"));
}

TEST(Config, UnknownKeyNamesKeyFileAndLine) {
  TempDir dir;
  write(dir.file("base.yaml"), "tracking:\n  iters: 10\n  itres: 5\n");
  write(dir.file("child.yaml"), "inherit_from: base.yaml\ntracking:\n  iters: 12\n");
  auto c = Config::load(dir.file("child.yaml"));
  ASSERT_TRUE(c.ok());
  ASSERT_TRUE(c->get_int("tracking.iters", 0).ok());
  const Status s = c->check_no_unknown_keys();
  ASSERT_FALSE(s.ok());
  EXPECT_TRUE(Contains(s.message(), "'tracking.itres'"));
  EXPECT_TRUE(Contains(s.message(), dir.file("base.yaml") + ":3:"));
  // Once something asks for it (or marks it known), it is no longer unknown.
  c->mark_known("tracking.itres");
  EXPECT_TRUE(c->check_no_unknown_keys().ok());
}

// "Billion laughs": nine lines of nested aliases would expand to 10^9 list items (or, with maps,
// 10^9 keys). The expansion bound (kMaxYamlNodes = 100000) refuses them at the line where the
// count crosses it, counted by hand: with lists, lines 1-4 hold 12349 nodes (map, keys, lists,
// items) and each *d on line 5 adds 11111, so the 8th crosses 100000; with maps of ten keys,
// lines 1-4 hold 24689 and each entry of line 5 adds 22222, so the 4th crosses it.
TEST(Config, AliasExpansionIsBounded) {
  TempDir dir;
  std::string lists = "a: &a [x, x, x, x, x, x, x, x, x, x]\n", maps = "a: &a {";
  for (int k = 0; k < 10; ++k) maps += (k ? ", k" : "k") + std::to_string(k) + ": 1";
  maps += "}\n";
  for (char level = 'b'; level <= 'i'; ++level) {
    const std::string prev(1, static_cast<char>(level - 1));
    lists += std::string(1, level) + ": &" + level + " [";
    maps += std::string(1, level) + ": &" + level + " {";
    for (int k = 0; k < 10; ++k) {
      lists += (k ? ", *" : "*") + prev;
      maps += (k ? ", k" : "k") + std::to_string(k) + ": *" + prev;
    }
    lists += "]\n";
    maps += "}\n";
  }
  const std::string what =
      ": YAML aliases expand the document beyond 100000 nodes (expected a configuration of keys and values; "
      "nested aliases that multiply?)";
  write(dir.file("lists.yaml"), lists);
  write(dir.file("maps.yaml"), maps);
  auto l = Config::load(dir.file("lists.yaml"));
  ASSERT_FALSE(l.ok());
  EXPECT_EQ(l.status().message(), dir.file("lists.yaml") + ":5" + what);
  auto m = Config::parse(maps, "maps.yaml");
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.status().message(), "maps.yaml:5" + what);
  // A node that aliases itself is a cycle no reader could finish.
  auto cycle = Config::parse("a: 1\nb: &b {c: *b}\n", "cyc.yaml");
  ASSERT_FALSE(cycle.ok());
  EXPECT_EQ(cycle.status().message(),
            "cyc.yaml:2: a YAML alias inside the node its anchor names (a cycle); expected an alias to a finished "
            "node");
  // Ordinary aliases still work, flattened like the node they name.
  auto ok = Config::parse("base: &base {lr: 0.01, iters: 5}\ntracking: *base\nlist: &l [1, 2]\nother: *l\n", "ok.yaml");
  ASSERT_TRUE(ok.ok()) << ok.status().message();
  EXPECT_EQ(ok->get_double("tracking.lr", 0).value(), 0.01);
  EXPECT_EQ(ok->get_int("tracking.iters", 0).value(), 5);
  EXPECT_EQ(ok->get_doubles("other", {}).value(), (std::vector<double>{1, 2}));
}

TEST(Config, BadValuesNameKeyFileAndLine) {
  auto c = Config::parse("a: hello\nb: 1.5\nc: maybe\nd: [1, x]\ne: nan\nf: 12abc\n", "cfg.yaml");
  ASSERT_TRUE(c.ok());
  auto a = c->get_double("a", 0);
  ASSERT_FALSE(a.ok());
  EXPECT_TRUE(Contains(a.status().message(), "cfg.yaml:1:"));
  EXPECT_TRUE(Contains(a.status().message(), "'a'"));
  EXPECT_TRUE(Contains(a.status().message(), "'hello'"));
  auto b = c->get_int("b", 0);
  ASSERT_FALSE(b.ok());
  EXPECT_TRUE(Contains(b.status().message(), "cfg.yaml:2:"));
  EXPECT_TRUE(Contains(b.status().message(), "integer"));
  auto cc = c->get_bool("c", false);
  ASSERT_FALSE(cc.ok());
  EXPECT_TRUE(Contains(cc.status().message(), "cfg.yaml:3:"));
  auto d = c->get_doubles("d", {});
  ASSERT_FALSE(d.ok());
  EXPECT_TRUE(Contains(d.status().message(), "cfg.yaml:4:"));
  auto e = c->get_double("e", 0);
  ASSERT_FALSE(e.ok());
  EXPECT_TRUE(Contains(e.status().message(), "finite"));
  auto f = c->get_int("f", 0);
  ASSERT_FALSE(f.ok());
  EXPECT_TRUE(Contains(f.status().message(), "cfg.yaml:6:"));
}

TEST(Config, TypedGettersAndDefaults) {
  auto c = Config::parse("n: -42\nx: 2.5e-3\nflag: true\noff: no\nlist: [1, 2.5, -3]\none: 7\ns: text here\n", "t");
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(*c->get_int("n", 0), -42);
  EXPECT_DOUBLE_EQ(*c->get_double("x", 0), 2.5e-3);
  EXPECT_TRUE(*c->get_bool("flag", false));
  EXPECT_FALSE(*c->get_bool("off", true));
  EXPECT_EQ(*c->get_doubles("list", {}), (std::vector<double>{1, 2.5, -3}));
  EXPECT_EQ(*c->get_doubles("one", {}), (std::vector<double>{7}));
  EXPECT_EQ(*c->get_string("s", ""), "text here");
  EXPECT_EQ(*c->get_int("absent", 9), 9);
  EXPECT_EQ(*c->get_doubles("absent_list", {1, 2}), (std::vector<double>{1, 2}));
  EXPECT_TRUE(c->check_no_unknown_keys().ok());
  EXPECT_EQ(c->keys_with_prefix("o"), (std::vector<std::string>{"off", "one"}));
}

TEST(Config, YamlSyntaxErrorNamesFileAndLine) {
  auto c = Config::parse("a: 1\nb: [1, 2\nc: 3\n", "broken.yaml");
  ASSERT_FALSE(c.ok());
  EXPECT_TRUE(Contains(c.status().message(), "broken.yaml"));
  auto top = Config::parse("- 1\n- 2\n", "list.yaml");
  ASSERT_FALSE(top.ok());
  EXPECT_TRUE(Contains(top.status().message(), "mapping"));
  auto empty = Config::parse("", "empty.yaml");
  ASSERT_TRUE(empty.ok());
  EXPECT_TRUE(empty->entries().empty());
}

TEST(Config, SetFromStringOverrides) {
  auto c = Config::parse("tracking:\n  iters: 10\n", "cfg.yaml");
  ASSERT_TRUE(c.ok());
  ASSERT_TRUE(c->set_from_string("tracking.iters=25").ok());
  ASSERT_TRUE(c->set_from_string("mapping.lr=0.5", "--set").ok());
  ASSERT_TRUE(c->set_from_string("name=a=b").ok());  // only the first '=' splits
  EXPECT_EQ(*c->get_int("tracking.iters", 0), 25);
  EXPECT_DOUBLE_EQ(*c->get_double("mapping.lr", 0), 0.5);
  EXPECT_EQ(*c->get_string("name", ""), "a=b");
  EXPECT_EQ(c->entries().at("tracking.iters").file, "--set");
  EXPECT_FALSE(c->set_from_string("novalue").ok());
  EXPECT_FALSE(c->set_from_string("=5").ok());
  // A bad override is reported against its source.
  ASSERT_TRUE(c->set_from_string("tracking.iters=many", "--set").ok());
  auto bad = c->get_int("tracking.iters", 0);
  ASSERT_FALSE(bad.ok());
  EXPECT_TRUE(Contains(bad.status().message(), "--set"));
  EXPECT_TRUE(Contains(bad.status().message(), "tracking.iters"));
}

TEST(Config, ToYamlRoundTripsThroughParse) {
  auto c = Config::parse(
      "tracking:\n  iters: 10\n  lr: 0.001\n  nested:\n    deep: yes\nlist: [1, 2, 3]\n"
      "title: 'a: b # not a comment'\nempty: ''\npath: /data/replica/room0\n",
      "cfg.yaml");
  ASSERT_TRUE(c.ok()) << c.status().message();
  // Defaults a getter used are written too.
  ASSERT_TRUE(c->get_double("mapping.weight", 0.25).ok());
  ASSERT_TRUE(c->get_string("mapping.mode", "local").ok());
  const std::string yaml = c->to_yaml();
  auto back = Config::parse(yaml, "resolved.yaml");
  ASSERT_TRUE(back.ok()) << back.status().message() << "\n" << yaml;
  std::map<std::string, std::string> want, got;
  for (const auto& [k, e] : c->entries()) want[k] = e.value;
  want["mapping.weight"] = "0.25";
  want["mapping.mode"] = "local";
  for (const auto& [k, e] : back->entries()) got[k] = e.value;
  EXPECT_EQ(got, want) << yaml;
  // And the typed values agree.
  EXPECT_EQ(*back->get_doubles("list", {}), (std::vector<double>{1, 2, 3}));
  EXPECT_TRUE(*back->get_bool("tracking.nested.deep", false));
  EXPECT_EQ(*back->get_string("title", ""), "a: b # not a comment");
}

TEST(Config, NonScalarKeysAndBadInheritFromAreErrorsNotExceptions) {
  auto k = Config::parse("ok: 1\n? [a, b]\n: 1\n", "keys.yaml");
  ASSERT_FALSE(k.ok());
  EXPECT_TRUE(Contains(k.status().message(), "keys.yaml"));
  TempDir dir;
  write(dir.file("c.yaml"), "inherit_from: [{a: 1}]\n");
  auto c = Config::load(dir.file("c.yaml"));
  ASSERT_FALSE(c.ok());
  EXPECT_TRUE(Contains(c.status().message(), "inherit_from"));
  write(dir.file("d.yaml"), "inherit_from: {a: 1}\n");
  EXPECT_FALSE(Config::load(dir.file("d.yaml")).ok());
  // A folder where a config file is expected.
  auto f = Config::load(dir.path());
  ASSERT_FALSE(f.ok());
  EXPECT_TRUE(Contains(f.status().message(), "folder"));
}

// Found by fuzz_config: an empty key ("": 1) made to_yaml take the last part of an empty list.
// Every dot-separated part of a key must have a name, in files and in --set.
TEST(Config, EmptyKeyPartsAreErrorsNamingFileAndLine) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"ok: 1\n\"\": 1\n", "empty.yaml:2"}, {"ok: 1\na:\n  \"\": 1\n", "empty.yaml:3"}, {"ok: 1\n\"a..b\": 1\n", "empty.yaml:2"}};
  for (const auto& [yaml, where] : cases) {
    auto c = Config::parse(yaml, "empty.yaml");
    ASSERT_FALSE(c.ok()) << yaml;
    EXPECT_TRUE(Contains(c.status().message(), where)) << c.status().message();
    EXPECT_TRUE(Contains(c.status().message(), "has an empty name part (expected names such as a.b)"))
        << c.status().message();
  }
  Config c;
  for (const std::string set : {".a=1", "a.=1", "a..b=1"}) {
    const Status s = c.set_from_string(set, "--set");
    ASSERT_FALSE(s.ok()) << set;
    EXPECT_EQ(s.message(), "--set: expected key=value with a key such as a.b, got '" + set + "'");
  }
  ASSERT_TRUE(c.set_from_string("a.b=1", "--set").ok());
  EXPECT_TRUE(Config::parse(c.to_yaml(), "resolved").ok());
}

// YAML text is UTF-8: a byte outside a well-formed sequence is an error naming the file, the line
// and the byte, before yaml-cpp sees it (its emitter wrote such a key back raw, and a key starting
// with 0xFE 0xFF then read as a UTF-16 byte-order mark; found by fuzz_config).
TEST(Config, InvalidUtf8IsAnErrorNamingFileLineAndByte) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"ok: 1\n'\xfe\xff\xff\xff':\n", "bad.yaml:2: byte 7 is not valid UTF-8 (expected UTF-8 text)"},
      {"'\xfe\xff\xff\xff':", "bad.yaml:1: byte 1 is not valid UTF-8 (expected UTF-8 text)"},   // the fuzz input
      {"a: 1\nb: 2\nc: \xc0\xaf\n", "bad.yaml:3: byte 13 is not valid UTF-8 (expected UTF-8 text)"},  // overlong '/'
      {"a: \xed\xa0\x80\n", "bad.yaml:1: byte 3 is not valid UTF-8 (expected UTF-8 text)"},          // surrogate
      {"a: \xf4\x90\x80\x80\n", "bad.yaml:1: byte 3 is not valid UTF-8 (expected UTF-8 text)"},      // > U+10FFFF
      {"a: x\xe2\x82", "bad.yaml:1: byte 4 is not valid UTF-8 (expected UTF-8 text)"},                // cut short
      {"field\xff\xff: 1\n", "bad.yaml:1: byte 5 is not valid UTF-8 (expected UTF-8 text)"},
      {std::string("a: 1\nb\0: 2\n", 11), "bad.yaml:2: byte 6 is the control character U+0000, which YAML does not allow"},
      {"a: \x1b[0m\n", "bad.yaml:1: byte 3 is the control character U+001B, which YAML does not allow"},
      {"a: x\xc2\x90\n", "bad.yaml:1: byte 4 is the control character U+0090, which YAML does not allow"},
      {"a: \xef\xbf\xbe\n", "bad.yaml:1: byte 3 is the control character U+FFFE, which YAML does not allow"}};
  for (const auto& [yaml, message] : cases) {
    auto c = Config::parse(yaml, "bad.yaml");
    ASSERT_FALSE(c.ok()) << message;
    EXPECT_EQ(c.status().message(), message);
  }
  // Well-formed sequences of two, three and four bytes load and survive the resolved YAML.
  auto c = Config::parse("name: \"caf\xc3\xa9 \xe2\x82\xac \xf0\x9d\x84\x9e\"\n", "ok.yaml");
  ASSERT_TRUE(c.ok()) << c.status().message();
  auto again = Config::parse(c->to_yaml(), "resolved");
  ASSERT_TRUE(again.ok()) << again.status().message();
  EXPECT_EQ(again->entries().at("name").value, "caf\xc3\xa9 \xe2\x82\xac \xf0\x9d\x84\x9e");
  Config set;
  const Status s = set.set_from_string("a.b=x\xff", "--set");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(), "--set: byte 5 of the assignment is not valid UTF-8 (expected UTF-8 text)");
}

// A --set value that loads as a map with a sequence key stays a string in the resolved YAML, which
// then loads again (found by fuzz_config).
TEST(Config, SetValueWithAComplexKeyStaysAStringInTheResolvedYaml) {
  Config complex;
  ASSERT_TRUE(complex.set_from_string("render.bounds=[0, 1, 0, 1]: 4", "--set").ok());
  ASSERT_TRUE(complex.set_from_string("system.bounds=[0, 1, 0, 1, 0, 1]", "--set").ok());
  auto reread = Config::parse(complex.to_yaml(), "resolved");
  ASSERT_TRUE(reread.ok()) << reread.status().message() << "\n" << complex.to_yaml();
  EXPECT_EQ(reread->entries().at("render.bounds").value, "[0, 1, 0, 1]: 4");
  EXPECT_EQ(reread->entries().at("system.bounds").value, "[0, 1, 0, 1, 0, 1]");
}

// yaml-cpp's plain style left 'levebase:\r' unquoted, which then read back as a map (found by
// fuzz_config): the resolved YAML falls back to double quotes when the plain text does not load
// back to the same values, and otherwise stays plain.
TEST(Config, ResolvedYamlLoadsBackToTheSameValues) {
  auto c = Config::parse("preset: paper\nld:\n  levebase:\r", "cr.yaml");
  ASSERT_TRUE(c.ok()) << c.status().message();
  const std::string value = c->entries().at("ld").value;
  auto back = Config::parse(c->to_yaml(), "resolved");
  ASSERT_TRUE(back.ok()) << back.status().message() << "\n" << c->to_yaml();
  EXPECT_EQ(back->entries().at("ld").value, value);
  EXPECT_EQ(back->entries().at("preset").value, "paper");
  // Ordinary values, a list without spaces included, stay plain.
  auto plain = Config::parse("tracking:\n  iterations: 3\nsystem:\n  bounds: [0,1,0,1,0,1]\n", "plain.yaml");
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ(plain->to_yaml(), "system:\n  bounds: [0, 1, 0, 1, 0, 1]\ntracking:\n  iterations: 3\n");
}

TEST(Config, KeyWithoutValueReportsItsOwnLine) {
  auto c = Config::parse("first: 1\nempty_one:\nlast: 2\n", "n.yaml");
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->entries().at("empty_one").value, "");
  ASSERT_TRUE(c->get_int("first", 0).ok());
  ASSERT_TRUE(c->get_int("last", 0).ok());
  const Status s = c->check_no_unknown_keys();
  ASSERT_FALSE(s.ok());
  EXPECT_TRUE(Contains(s.message(), "n.yaml:2:"));
  EXPECT_TRUE(Contains(s.message(), "'empty_one'"));
}

TEST(Config, MergeOverridesKeyByKey) {
  auto a = Config::parse("x: 1\ny: 2\n", "a");
  auto b = Config::parse("y: 3\nz: 4\n", "b");
  a->merge(*b);
  EXPECT_EQ(*a->get_int("x", 0), 1);
  EXPECT_EQ(*a->get_int("y", 0), 3);
  EXPECT_EQ(*a->get_int("z", 0), 4);
  EXPECT_EQ(a->entries().at("y").file, "b");
}

}  // namespace
}  // namespace unislam
