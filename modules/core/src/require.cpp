#include "raslam/core/require.hpp"

#include <stdexcept>

namespace raslam {

void RequireOption(const char* options, bool ok, const std::string& field, const std::string& condition) {
  if (!ok) throw std::invalid_argument(std::string(options) + "." + field + " must be " + condition);
}

}  // namespace raslam
