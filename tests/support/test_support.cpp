#include "test_support.hpp"

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace raslam {
void PrintTo(const Pose2& pose, std::ostream* os) {
  *os << "(x=" << pose.x() << " m, y=" << pose.y() << " m, theta=" << pose.theta() << " rad)";
}
}  // namespace raslam

namespace raslam::testing {

std::optional<std::string> DataDir() {
  const char* env = std::getenv("RASLAM_DATA");
  const std::string dir = (env != nullptr && *env != '\0') ? env : RASLAM_DEFAULT_DATA_DIR;
  if (!std::filesystem::is_directory(dir)) return std::nullopt;
  return dir;
}

bool DataRequired() {
  const char* required = std::getenv("RASLAM_DATA_REQUIRED");
  return (required != nullptr && std::string(required) == "1") || std::getenv("CI") != nullptr;
}

std::string FixtureDir() { return RASLAM_TEST_FIXTURE_DIR; }

std::string BinDir() {
  const char* env = std::getenv("RASLAM_BIN_DIR");
  return env != nullptr ? env : RASLAM_DEFAULT_BIN_DIR;
}

ProgramOutcome RunProgram(const std::string& name, const std::string& arguments) {
  const std::string dir = MakeTempDir();
  const std::string command =
      "'" + BinDir() + "/" + name + "' " + arguments + " >'" + dir + "/out' 2>'" + dir + "/err' </dev/null";
  const int raw = std::system(command.c_str());
  ProgramOutcome outcome;
  outcome.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  outcome.out = ReadText(dir + "/out");
  outcome.err = ReadText(dir + "/err");
  std::filesystem::remove_all(dir);
  return outcome;
}

std::string MakeTempDir() {
  std::string pattern = (std::filesystem::temp_directory_path() / "raslam_test_XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
  return pattern;
}

std::string WriteText(const std::string& name, const std::string& text) {
  const std::string path = MakeTempDir() + "/" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

double JsonNumber(const std::string& json, const std::string& key, std::size_t from) {
  const std::size_t at = json.find("\"" + key + "\": ", from);
  if (at == std::string::npos) return std::nan("");
  return std::strtod(json.c_str() + at + key.size() + 4, nullptr);
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

::testing::AssertionResult PosesNear(const Pose2& expected, const Pose2& actual, double tolerance_meters,
                                     double tolerance_radians) {
  const bool ok = std::abs(expected.x() - actual.x()) <= tolerance_meters &&
                  std::abs(expected.y() - actual.y()) <= tolerance_meters &&
                  std::abs(NormalizeAngle(expected.theta() - actual.theta())) <= tolerance_radians;
  std::ostringstream text;
  PrintTo(expected, &text);
  text << " vs actual ";
  PrintTo(actual, &text);
  if (ok) return ::testing::AssertionSuccess() << text.str();
  return ::testing::AssertionFailure() << "expected " << text.str() << " (tolerance " << tolerance_meters << " m, "
                                       << tolerance_radians << " rad)";
}

}  // namespace raslam::testing
