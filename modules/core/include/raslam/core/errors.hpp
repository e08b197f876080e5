#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>

namespace raslam {

/// Bad input data: a malformed line, a value out of range, an unreadable or empty file.
/// Carries the file and the 1-based line (0 when the error is about the file as a whole);
/// `what()` reads "FILE:LINE: message" (or "FILE: message").
class InputError : public std::runtime_error {
 public:
  InputError(std::string file, std::size_t line, const std::string& message);

  const std::string& file() const { return file_; }
  std::size_t line() const { return line_; }
  const std::string& message() const { return message_; }

 private:
  std::string file_;
  std::size_t line_;
  std::string message_;
};

/// An output could not be written (unwritable directory, full disk).
class OutputError : public std::runtime_error {
 public:
  OutputError(std::string file, const std::string& message);
  const std::string& file() const { return file_; }

 private:
  std::string file_;
};

}  // namespace raslam
