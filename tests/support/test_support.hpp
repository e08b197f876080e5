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

/// True when a missing real-data folder must fail the tests that need it rather than skip them:
/// RASLAM_DATA_REQUIRED=1 (.ci/run sets it) or CI set (as CI services do).
bool DataRequired();

/// Directory of the small fixture files committed under tests/data.
std::string FixtureDir();

/// Directory of the built executables: $RASLAM_BIN_DIR, else the build tree's bin/.
std::string BinDir();

/// What a program run by RunProgram did.
struct ProgramOutcome {
  int status = -1;  ///< exit status; -1 when it did not exit normally (a signal)
  std::string out;  ///< stdout
  std::string err;  ///< stderr
};

/// Runs the executable `name` of BinDir() with `arguments` (shell words, quoted where needed),
/// stdin from /dev/null, and returns its exit status and output.
ProgramOutcome RunProgram(const std::string& name, const std::string& arguments);

/// A fresh, empty temporary directory, unique per call.
std::string MakeTempDir();

/// Writes `text` byte for byte to a file called `name` in a fresh temporary directory; returns
/// its path.
std::string WriteText(const std::string& name, const std::string& text);

/// The whole file as bytes ("" when it cannot be read).
std::string ReadText(const std::string& path);

/// The number after `"key": ` in a JSON text (the first occurrence after `from`); NaN if absent.
double JsonNumber(const std::string& json, const std::string& key, std::size_t from = 0);

/// Pose matcher: |Δx|, |Δy| <= tolerance_meters and |Δθ| <= tolerance_radians; prints both poses.
::testing::AssertionResult PosesNear(const Pose2& expected, const Pose2& actual, double tolerance_meters,
                                     double tolerance_radians);

}  // namespace raslam::testing

namespace raslam {
void PrintTo(const Pose2& pose, std::ostream* os);
}  // namespace raslam

/// Skips the test, saying why, when the real-data folder is absent; where the data is required
/// (DataRequired()) a missing folder fails instead, so CI never skips silently.
#define RASLAM_REQUIRE_DATA(relative, out_path)                                            \
  do {                                                                                     \
    const auto raslam_dir_ = ::raslam::testing::DataDir();                                 \
    if (!raslam_dir_) {                                                                    \
      if (::raslam::testing::DataRequired())                                               \
        FAIL() << "the real data folder is missing and RASLAM_DATA_REQUIRED or CI is set"; \
      GTEST_SKIP() << "real data folder absent (set RASLAM_DATA or put ../shared/data "    \
                      "beside the project); skipping";                                     \
    }                                                                                      \
    (out_path) = *raslam_dir_ + "/" + (relative);                                          \
  } while (false)
