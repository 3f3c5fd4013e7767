#pragma once
// Exceptions thrown by every rainflood library. Only src/app/main.cpp catches them,
// prints the one-line message and returns a non-zero exit code.
#include <stdexcept>
#include <string>

#include "core/text.hpp"

namespace rainflood {

/// Base of every error rainflood reports. The message is one line that names the
/// component, the input (file, key) and what was expected. Whatever it quotes (a line of a user's
/// file, a library's message) is made printable and one line here: core::one_line.
class Error : public std::runtime_error {
public:
  explicit Error(const std::string& message) : std::runtime_error(core::one_line(message)) {}
  explicit Error(const char* message) : Error(std::string(message)) {}
};

/// A bad scenario or command-line value: names the key, the value and the allowed range.
class ConfigError : public Error {
public:
  using Error::Error;
};

/// An input file that cannot be used: names the file and the problem.
class InputError : public Error {
public:
  using Error::Error;
};

/// A failure while writing or reading a file that is not the user's fault.
class IoError : public Error {
public:
  using Error::Error;
};

/// A CUDA runtime error: names the call or kernel, file and line.
class CudaError : public Error {
public:
  using Error::Error;
};

/// A backend that this build or this machine does not have.
class BackendUnavailable : public Error {
public:
  using Error::Error;
};

}  // namespace rainflood
