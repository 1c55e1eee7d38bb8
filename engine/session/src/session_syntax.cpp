// A session's text to its YAML tree, with the checks that must come before the tree is read:
// the file's size and encoding, YAML syntax errors at the line a person would fix, and the
// top level a mapping.
#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/yaml.h>

#include <string>

#include "mpc/common/error.hpp"
#include "mpc/common/text.hpp"
#include "mpc/session/limits.hpp"
#include "session_yaml.hpp"

namespace mpc {
namespace {

using namespace session_yaml;

/// "line 5, column 7" (1-based) of a parser mark.
std::string position(const YAML::Mark& mark) {
  return "line " + std::to_string(mark.line + 1) + ", column " + std::to_string(mark.column + 1);
}

void check_size_and_encoding(const std::string& text, const std::string& source) {
  const std::size_t max_bytes = run_limits().max_session_bytes;
  if (text.size() > max_bytes) {
    throw InputError(source, "the file is " + std::to_string(text.size()) + " bytes; session files are limited to " +
                                 std::to_string(max_bytes >> 20) +
                                 " MiB (put large matrices in .mtx, .csv or .mat files beside it)");
  }
  const std::string encoding = non_utf8_description(text);
  if (!encoding.empty())
    throw InputError(source, "the file is " + encoding + "; session files are UTF-8: save it as UTF-8");
}

/// An upper estimate of the list entries in a YAML text, without parsing it: commas and "- "
/// items outside comments (a comma inside a quoted text counts too, which only overestimates).
long long estimated_values(const std::string& text) {
  long long n = 0;
  bool line_start = true, in_comment = false;
  char prev = '\n';
  for (const char c : text) {
    if (c == '\n') {
      line_start = true;
      in_comment = false;
    } else if (!in_comment) {
      if (c == '#' && (prev == ' ' || prev == '\t' || prev == '\n')) {
        in_comment = true;
      } else if (c == ',') {
        ++n;
      } else if (c == '-' && line_start) {
        ++n;  // a block sequence item (or a negative number's sign: an overestimate)
      }
      if (c != ' ' && c != '\t') line_start = false;
    }
    prev = c;
  }
  return n;
}

void check_value_count(const std::string& text, const std::string& source) {
  const long long max_values = run_limits().max_session_values;
  const long long n = estimated_values(text);
  if (n > max_values) {
    throw InputError(source, "the file holds about " + std::to_string(n) + " list entries; the limit is " +
                                 std::to_string(max_values) +
                                 " (put large matrices in .mtx, .csv or .mat files beside it)");
  }
}

/// True if the quoted scalar opening at `pos` is closed before the end of the text. The parser
/// accepts a quote left open to the end of the file (a multi-line scalar swallowing every key
/// after it), so this is where it is caught.
bool quote_closed(const std::string& text, std::size_t pos) {
  const char quote = text[pos];
  for (std::size_t i = pos + 1; i < text.size(); ++i) {
    if (quote == '"' && text[i] == '\\') {
      ++i;  // an escaped character
    } else if (text[i] == quote) {
      if (quote == '\'' && i + 1 < text.size() && text[i + 1] == '\'') {
        ++i;  // '' is a quote inside single quotes
      } else {
        return true;
      }
    }
  }
  return false;
}

/// Every quoted scalar (key or value) of the tree is closed; the first that is not is named
/// at the line and column of its opening quote.
void check_quotes_closed(const YAML::Node& node, const std::string& text, const std::string& source, int depth = 0) {
  if (depth > 64) return;  // sessions nest a few levels; deeper trees are not sessions anyway
  if (node.IsScalar()) {
    const auto pos = static_cast<std::size_t>(node.Mark().pos);
    if (node.Tag() == "!" && pos < text.size() && (text[pos] == '"' || text[pos] == '\'') && !quote_closed(text, pos)) {
      throw InputError(source, "YAML syntax error at " + position(node.Mark()) + ": the " +
                                   (text[pos] == '"' ? "double" : "single") +
                                   " quote opened here is never closed; add the closing quote");
    }
  } else if (node.IsSequence()) {
    for (const YAML::Node& child : node) check_quotes_closed(child, text, source, depth + 1);
  } else if (node.IsMap()) {
    for (const auto& kv : node) {
      check_quotes_closed(kv.first, text, source, depth + 1);
      check_quotes_closed(kv.second, text, source, depth + 1);
    }
  }
}

}  // namespace

YAML::Node session_yaml::load_session_tree(const std::string& yaml_text, const std::string& source) {
  check_size_and_encoding(yaml_text, source);
  check_value_count(yaml_text, source);
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::DeepRecursion& e) {
    throw InputError(source, "YAML nesting too deep (past the parser's limit) at " + position(e.mark) +
                                 "; a session nests a few levels: look for unbalanced [ ] or { } brackets");
  } catch (const YAML::Exception& e) {
    throw InputError(source, "YAML syntax error at " + position(e.mark) + ": " + e.msg + "; fix the file's syntax");
  }
  check_quotes_closed(root, yaml_text, source);
  if (!present(root)) {
    throw InputError(source, "the session is empty; expected at least model: and controller: sections");
  }
  if (!root.IsMap()) {
    throw InputError(source,
                     "expected key: value pairs at the top level (" + join(kTopKeys) + "), got " + describe(root));
  }
  return root;
}

}  // namespace mpc
