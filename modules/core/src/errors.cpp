#include "raslam/core/errors.hpp"

#include <utility>

namespace raslam {
namespace {

std::string Locate(const std::string& file, std::size_t line, const std::string& message) {
  if (line == 0) return file + ": " + message;
  return file + ":" + std::to_string(line) + ": " + message;
}

}  // namespace

InputError::InputError(std::string file, std::size_t line, const std::string& message)
    : std::runtime_error(Locate(file, line, message)), file_(std::move(file)), line_(line), message_(message) {}

OutputError::OutputError(std::string file, const std::string& message)
    : std::runtime_error(file + ": " + message), file_(std::move(file)) {}

}  // namespace raslam
