#pragma once
/// @file
/// The error geometry I/O reports bad files and bad arguments with.

#include <stdexcept>
#include <string>

namespace binpick::geometry {

/// A file that cannot be read, written or understood, or an argument that makes no sense.
/// what() names the file (when there is one) and what is wrong: "part.pcd: header: FIELDS has
/// 3 names but SIZE has 2". kind() tells the two apart, so that a command can say which (its
/// exit code: 3 for a file, 1 for bad input).
class GeometryError : public std::runtime_error {
 public:
  enum class Kind {
    kFile,      ///< A file cannot be read or written, or its contents are malformed.
    kArgument,  ///< A value given makes no sense (a parameter, a size, an empty mesh).
  };
  /// An argument that makes no sense.
  explicit GeometryError(const std::string& what) : std::runtime_error(what), kind_(Kind::kArgument) {}
  /// A problem with `file`; an empty `file` makes it an argument's.
  GeometryError(const std::string& file, const std::string& what)
      : std::runtime_error(file.empty() ? what : file + ": " + what), kind_(file.empty() ? Kind::kArgument : Kind::kFile) {}
  [[nodiscard]] Kind kind() const { return kind_; }

 private:
  Kind kind_;
};

/// Unit a mesh or cloud file is written in.
enum class LengthUnit { kMillimetre, kMetre };

/// "mm" or "m"; anything else throws GeometryError naming the text.
LengthUnit ParseLengthUnit(const std::string& text);
/// Metres per file unit: 1e-3 for mm, 1 for m.
double MetresPer(LengthUnit unit);

}  // namespace binpick::geometry
