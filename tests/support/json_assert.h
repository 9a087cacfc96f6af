// JSON assertions that parse instead of searching text: a document is parsed once, then values
// are checked by JSON pointer ("/totals/failed_frames"), so a key in the wrong object, a value of
// the wrong type or an unparseable file fails where a substring search would pass.
//
//   nlohmann::json st;
//   ASSERT_TRUE(ParseJson(text, &st));
//   EXPECT_TRUE(JsonEq(st, "/totals/failed_frames", 1));
#pragma once

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace unislam::test {

// Parses `text` into *out; on failure the assertion carries the parser's message.
inline ::testing::AssertionResult ParseJson(const std::string& text, nlohmann::json* out) {
  try {
    *out = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    *out = nlohmann::json();
    return ::testing::AssertionFailure() << "not JSON: " << e.what() << "\n" << text.substr(0, 400);
  }
  return ::testing::AssertionSuccess();
}

// Reads and parses the file at `path` into *out.
inline ::testing::AssertionResult ReadJsonFile(const std::string& path, nlohmann::json* out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return ::testing::AssertionFailure() << "cannot read " << path;
  std::stringstream ss;
  ss << in.rdbuf();
  const ::testing::AssertionResult r = ParseJson(ss.str(), out);
  if (!r) return ::testing::AssertionFailure() << path << ": " << r.message();
  return r;
}

// The value at JSON pointer `ptr` exists.
inline ::testing::AssertionResult JsonHas(const nlohmann::json& j, const std::string& ptr) {
  if (j.contains(nlohmann::json::json_pointer(ptr))) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "no value at " << ptr;
}

// The value at JSON pointer `ptr` exists and equals `want` (JSON equality: 1 == 1.0, "1" != 1).
inline ::testing::AssertionResult JsonEq(const nlohmann::json& j, const std::string& ptr, const nlohmann::json& want) {
  const nlohmann::json::json_pointer p(ptr);
  if (!j.contains(p)) return ::testing::AssertionFailure() << "no value at " << ptr << " (want " << want.dump() << ")";
  const nlohmann::json& got = j.at(p);
  if (got == want) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << ptr << " is " << got.dump() << ", want " << want.dump();
}

// The string at JSON pointer `ptr` contains `needle` (for messages that embed a path or value).
inline ::testing::AssertionResult JsonStringContains(const nlohmann::json& j, const std::string& ptr,
                                                     const std::string& needle) {
  const nlohmann::json::json_pointer p(ptr);
  if (!j.contains(p)) return ::testing::AssertionFailure() << "no value at " << ptr;
  const nlohmann::json& got = j.at(p);
  if (!got.is_string()) return ::testing::AssertionFailure() << ptr << " is " << got.dump() << ", not a string";
  if (got.get<std::string>().find(needle) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << ptr << " is " << got.dump() << ", which does not contain '" << needle << "'";
}

}  // namespace unislam::test
