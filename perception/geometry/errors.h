#pragma once
/// @file
/// The error geometry I/O reports bad files and bad arguments with.

#include <stdexcept>
#include <string>

namespace binpick::geometry {

/// A file that cannot be read or written, or an argument that makes no sense. what() names the
/// file (when there is one) and what is wrong: "part.pcd: header: FIELDS has 3 names but SIZE
/// has 2".
class GeometryError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
  GeometryError(const std::string& file, const std::string& what)
      : std::runtime_error(file.empty() ? what : file + ": " + what) {}
};

/// Unit a mesh or cloud file is written in.
enum class LengthUnit { kMillimetre, kMetre };

/// "mm" or "m"; anything else throws GeometryError naming the text.
LengthUnit ParseLengthUnit(const std::string& text);
/// Metres per file unit: 1e-3 for mm, 1 for m.
double MetresPer(LengthUnit unit);

}  // namespace binpick::geometry
