// `raslam config --defaults` (pipeline::ToYaml) lists every option a run uses: every field of
// every options struct reachable from RunOptions, read from the headers that declare them, so a
// field added to a struct and not to config.cpp's table fails here.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "raslam/core/errors.hpp"
#include "raslam/pipeline/config.hpp"
#include "raslam/pipeline/runner.hpp"
#include "test_support.hpp"

namespace raslam::pipeline {
namespace {

struct Field {
  std::string type, name;
};

// struct name -> its data members, from every public header of the modules.
std::map<std::string, std::vector<Field>> StructsInHeaders() {
  std::map<std::string, std::vector<Field>> structs;
  const std::regex open(R"(^struct (\w+) \{)");
  const std::regex member(R"(^  (?:const )?([\w:<>]+) (\w+)(?: = [^;]*|\{[^;]*\})?;)");
  for (const auto& entry : std::filesystem::recursive_directory_iterator(std::string(RASLAM_SOURCE_DIR) + "/modules")) {
    if (entry.path().extension() != ".hpp" || entry.path().string().find("/include/") == std::string::npos) continue;
    std::istringstream text(testing::ReadText(entry.path().string()));
    std::string current;
    for (std::string line; std::getline(text, line);) {
      std::smatch m;
      if (std::regex_search(line, m, open)) {
        current = m[1];
        structs[current];
      } else if (line.rfind("};", 0) == 0) {
        current.clear();
      } else if (!current.empty() && std::regex_search(line, m, member) &&
                 line.substr(0, line.find('=')).find('(') == std::string::npos) {  // not a function
        structs[current].push_back({m[1], m[2]});
      }
    }
  }
  return structs;
}

// The dotted keys ToYaml writes ("a.b.c" for c under b under a).
std::set<std::string> YamlKeys(const std::string& yaml) {
  std::set<std::string> keys;
  std::vector<std::string> path;
  std::istringstream text(yaml);
  for (std::string line; std::getline(text, line);) {
    if (line.empty() || line[0] == '#') continue;
    const std::size_t indent = line.find_first_not_of(' ') / 2;
    const std::string key = line.substr(line.find_first_not_of(' '), line.find(':') - line.find_first_not_of(' '));
    path.resize(indent);
    path.push_back(key);
    std::string dotted;
    for (const std::string& part : path) dotted += (dotted.empty() ? "" : ".") + part;
    keys.insert(dotted);
  }
  return keys;
}

// Fields a run takes from elsewhere than the options file, and why.
const std::map<std::string, std::string> kNotInTheFile = {
    {"mode", "the command line's --mode"},
    {"grid_enabled", "the input format (off for detections without scans)"},
    {"scan_match.match_with_odometry", "mode localize sets it from localize.match_scans_with_odometry"},
    {"scan_match.map_corrects_the_pose", "the mode sets it (off in mode icp)"},
    {"start_map_from_robot", "the command line's --start"},
};

void Walk(const std::map<std::string, std::vector<Field>>& structs, const std::string& type, const std::string& prefix,
          std::vector<std::string>* leaves) {
  for (const Field& f : structs.at(type)) {
    const std::string path = prefix.empty() ? f.name : prefix + "." + f.name;
    const std::string base = f.type.substr(f.type.rfind(':') == std::string::npos ? 0 : f.type.rfind(':') + 1);
    if (structs.count(base) != 0 && base.size() > 7 && base.compare(base.size() - 7, 7, "Options") == 0) {
      Walk(structs, base, path, leaves);
    } else {
      leaves->push_back(path);
    }
  }
}

TEST(Config, DefaultsListEveryOptionOfEveryStructARunUses) {
  const auto structs = StructsInHeaders();
  ASSERT_TRUE(structs.count("RunOptions")) << "RunOptions not found in the headers";
  std::vector<std::string> leaves;
  Walk(structs, "RunOptions", "", &leaves);
  ASSERT_GT(leaves.size(), 150u);  // the walk found the nested structs
  const std::set<std::string> keys = YamlKeys(ToYaml(RunOptions()));
  std::size_t checked = 0;
  for (const std::string& leaf : leaves) {
    if (kNotInTheFile.count(leaf) != 0) {
      EXPECT_EQ(keys.count(leaf), 0u) << leaf << " is in the file, but " << kNotInTheFile.at(leaf);
      continue;
    }
    EXPECT_EQ(keys.count(leaf), 1u) << leaf << " is an option no configuration file can set";
    ++checked;
  }
  std::printf("[ measured ] %zu options checked, %zu taken from elsewhere\n", checked, kNotInTheFile.size());
  for (const auto& [leaf, why] : kNotInTheFile)
    EXPECT_NE(std::find(leaves.begin(), leaves.end(), leaf), leaves.end()) << leaf << " is no longer a field";
}

// The enum options read and write their names.
TEST(Config, EnumOptionsReadTheirNames) {
  RunOptions changed;
  changed.loop_closure.optimizer.algorithm = loop_closure::Algorithm::kGaussNewton;
  changed.loop_closure.optimizer.kernel = loop_closure::RobustKernel::kHuber;
  const std::string yaml = ToYaml(changed);
  EXPECT_NE(yaml.find("algorithm: gauss-newton  # name; default levenberg-marquardt"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("kernel: huber  # name; default cauchy"), std::string::npos) << yaml;
  const RunOptions read = LoadRunOptions(testing::WriteText("options.yaml", yaml));
  EXPECT_EQ(read.loop_closure.optimizer.algorithm, loop_closure::Algorithm::kGaussNewton);
  EXPECT_EQ(read.loop_closure.optimizer.kernel, loop_closure::RobustKernel::kHuber);
  const std::string bad = testing::WriteText("bad.yaml", "loop_closure:\n  optimizer:\n    kernel: tukey\n");
  try {
    LoadRunOptions(bad);
    FAIL() << "an unknown kernel name was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("none, huber or cauchy"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(":3"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace raslam::pipeline
