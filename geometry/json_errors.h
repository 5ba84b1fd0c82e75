// nlohmann's exception texts in plain words: its what() leads with a tag such as
// "[json.exception.parse_error.101]" and a parser's grammar state, which say nothing to a user.
#pragma once

#include <nlohmann/json.hpp>

#include <string>

namespace sb {

// A parse error (the text is not JSON), as against a valid document of the wrong shape:
// nlohmann numbers parse errors 1xx.
inline bool is_json_parse_error(const nlohmann::json::exception& e) { return e.id >= 100 && e.id < 200; }

// "not valid JSON at line 2, column 1: unexpected end of input (the file ends early: truncated?)"
// for a parse error; the message without its tag otherwise ("key 'frames' not found", "type must
// be number, but is string").
inline std::string json_problem(const nlohmann::json::exception& e) {
  std::string text = e.what();
  if (text.rfind("[json.exception.", 0) == 0)
    if (const auto close = text.find("] "); close != std::string::npos) text.erase(0, close + 2);
  if (!is_json_parse_error(e)) return text;
  std::string where;
  if (text.rfind("parse error at ", 0) == 0) {
    const auto colon = text.find(": ");
    where = " at " + text.substr(15, colon == std::string::npos ? std::string::npos : colon - 15);
    text = colon == std::string::npos ? std::string() : text.substr(colon + 2);
  }
  if (const auto dash = text.find(" - "); text.rfind("syntax error", 0) == 0 && dash != std::string::npos)
    text.erase(0, dash + 3);
  if (text.find("unexpected end of input") != std::string::npos) text += " (the file ends early: truncated?)";
  return "not valid JSON" + where + (text.empty() ? "" : ": " + text);
}

}  // namespace sb
