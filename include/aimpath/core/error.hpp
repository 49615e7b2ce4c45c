// Exceptions for input the user gave. The library never prints and never exits; the
// command-line front end maps these types to the exit codes in docs/formats.md.
// Expected failures of an algorithm (a ray that misses, an unreachable pose) are values
// (std::optional, status enums), not exceptions.
#pragma once

#include <stdexcept>
#include <string>

namespace aimpath {

/// Base of every aimpath exception.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The content of a file or argument is malformed or out of range. The message is one
/// line: what, where, expected vs found ("scan.ply: byte 1048: vertex 3 of 1000: file ends").
class InputError : public Error {
 public:
  using Error::Error;
};

/// A file cannot be opened, read, written or renamed (missing, permissions, disk full).
class IoError : public Error {
 public:
  using Error::Error;
};

/// Valid input on which the requested computation cannot succeed (no plane among the
/// points, a target ray that misses the surface, a gap in a transect). The message names
/// the item (target index, segment) and the place.
class ProcessingError : public Error {
 public:
  using Error::Error;
};

}  // namespace aimpath
