// Errors are part of the interface: each kind maps to one documented exit code (README.md).
#pragma once

#include <stdexcept>
#include <string>

namespace culsm {

enum ExitCode : int {
  kExitOk = 0,
  kExitUsage = 1,
  kExitInput = 2,
  kExitUnstable = 3,
  kExitIo = 4,
  kExitResource = 5,
  kExitDevice = 6,
};

// Base of all engine errors; what() is the complete one-line message.
class Error : public std::runtime_error {
 public:
  Error(ExitCode code, const std::string& msg) : std::runtime_error(msg), code_(code) {}
  ExitCode code() const { return code_; }

 private:
  ExitCode code_;
};

// A malformed line or impossible value: "FILE:LINE: message".
class InputError : public Error {
 public:
  InputError(const std::string& file, long line, const std::string& msg)
      : Error(kExitInput, file + ":" + std::to_string(line) + ": " + msg) {}
  explicit InputError(const std::string& msg) : Error(kExitInput, msg) {}
};

class IoError : public Error {
 public:
  explicit IoError(const std::string& msg) : Error(kExitIo, msg) {}
};

class UnstableError : public Error {
 public:
  explicit UnstableError(const std::string& msg) : Error(kExitUnstable, msg) {}
};

class ResourceError : public Error {
 public:
  explicit ResourceError(const std::string& msg) : Error(kExitResource, msg) {}
};

}  // namespace culsm
