#pragma once

#include <optional>
#include <ostream>
#include <string>

#include <gtest/gtest.h>

#include "raslam/core/pose2.hpp"

namespace raslam::testing {

/// The real-data folder: $RASLAM_DATA, else ../shared/data beside the project. nullopt when the
/// folder does not exist.
std::optional<std::string> DataDir();

/// Directory of the small fixture files committed under tests/data.
std::string FixtureDir();

/// Directory of the built executables: $RASLAM_BIN_DIR, else the build tree's bin/.
std::string BinDir();

/// A fresh, empty temporary directory, unique per call.
std::string MakeTempDir();

/// Writes `text` byte for byte to a file called `name` in a fresh temporary directory; returns
/// its path.
std::string WriteText(const std::string& name, const std::string& text);

/// The whole file as bytes ("" when it cannot be read).
std::string ReadText(const std::string& path);

/// Pose matcher: |Δx|, |Δy| <= tolerance_meters and |Δθ| <= tolerance_radians; prints both poses.
::testing::AssertionResult PosesNear(const Pose2& expected, const Pose2& actual,
                                     double tolerance_meters, double tolerance_radians);

}  // namespace raslam::testing

namespace raslam {
void PrintTo(const Pose2& pose, std::ostream* os);
}  // namespace raslam

/// Skips the test, saying why, when the real-data file `relative` (under the data folder) is
/// absent; under CI (CI=true) a missing data folder fails instead, so CI never skips silently.
#define RASLAM_REQUIRE_DATA(relative, out_path)                                        \
  do {                                                                                 \
    const auto raslam_dir_ = ::raslam::testing::DataDir();                             \
    if (!raslam_dir_) {                                                                \
      if (std::getenv("CI") != nullptr) FAIL() << "CI run without the data folder";    \
      GTEST_SKIP() << "real data folder absent (set RASLAM_DATA or put ../shared/data " \
                      "beside the project); skipping";                                 \
    }                                                                                  \
    (out_path) = *raslam_dir_ + "/" + (relative);                                      \
  } while (false)
