#pragma once
// Reads the generated section of a doc file: the text between the BEGIN and END markers.

#include <fstream>
#include <sstream>
#include <string>

namespace binpick::testing {

inline constexpr const char* kBeginMarker = "<!-- BEGIN GENERATED: ";
inline constexpr const char* kEndMarker = "<!-- END GENERATED -->";

/// The text after the line `<!-- BEGIN GENERATED: <what> -->` and before `<!-- END GENERATED -->`
/// in `path` (relative to the source tree), or an explanation starting with "ERROR".
inline std::string GeneratedSection(const std::string& path, const std::string& what) {
  std::ifstream in(std::string(BINPICK_SOURCE_DIR) + "/" + path);
  if (!in) return "ERROR: cannot open " + path;
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  const std::string begin = std::string(kBeginMarker) + what + " -->\n";
  const auto start = text.find(begin);
  if (start == std::string::npos) return "ERROR: no line " + begin + " in " + path;
  const auto body = start + begin.size();
  const auto end = text.find(kEndMarker, body);
  if (end == std::string::npos) return "ERROR: no end marker in " + path;
  return text.substr(body, end - body);
}

}  // namespace binpick::testing
