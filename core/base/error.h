#pragma once
// Errors with context: every failure names the file or item and the problem.
#include <stdexcept>
#include <string>

namespace parallax {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
  Error(const std::string& context, const std::string& problem)
      : std::runtime_error(context + ": " + problem) {}
};

// A write failed for want of space (the file system, or its inodes): the caller frees what it kept
// for a resume so the space comes back.
class DiskFull : public Error {
 public:
  using Error::Error;
};

// Thrown when the user cancels a stage; callers roll back and report "cancelled".
class Cancelled : public std::runtime_error {
 public:
  Cancelled() : std::runtime_error("cancelled") {}
};

}  // namespace parallax
