// raslam optimize: the pose-graph back end on a g2o file.
#include "optimize_command.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include "json_writer.hpp"
#include "raslam/loop_closure/initialization.hpp"
#include "raslam/loop_closure/pose_graph.hpp"
#include "raslam/map_io/g2o.hpp"

namespace raslam::tool {

const char* const kOptimizeUsage =
    "  raslam optimize IN.g2o[.gz] --out OUT.g2o [--init lago|file|chain|tree] [--algorithm lm|gn]\n"
    "             [--kernel none|huber|cauchy] [--kernel-width W] [--max-iterations N] [--tolerance T] [--json]\n"
    "      --init lago (default) is a linear orientation-then-position guess from the edges; file keeps the\n"
    "      file's poses, chain composes the i->i+1 edges, tree a breadth-first spanning tree\n";

namespace {

using loop_closure::Algorithm;
using loop_closure::RobustKernel;

struct Options {
  std::string in;
  std::string out;
  loop_closure::Initialization initialization = loop_closure::Initialization::kLago;
  loop_closure::OptimizerOptions optimizer;
  bool json = false;
};

double ParseNumber(const std::string& flag, const std::string& text) {
  try {
    std::size_t used = 0;
    const double value = std::stod(text, &used);
    if (used == text.size()) return value;
  } catch (const std::exception&) {
  }
  throw OptimizeUsageError(flag + " needs a number, not '" + text + "'");
}

Options Parse(int argc, char** argv, int first) {
  Options options;
  for (int i = first; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--json") {
      options.json = true;
      continue;
    }
    if (arg.rfind("--", 0) != 0) {
      if (!options.in.empty()) throw OptimizeUsageError("optimize takes one input graph");
      options.in = arg;
      continue;
    }
    if (i + 1 >= argc) throw OptimizeUsageError(arg + " needs a value");
    const std::string value = argv[++i];
    if (arg == "--out") {
      options.out = value;
    } else if (arg == "--init") {
      try {
        options.initialization = loop_closure::ParseInitialization(value);
      } catch (const std::invalid_argument& e) {
        throw OptimizeUsageError(e.what());
      }
    } else if (arg == "--algorithm") {
      if (value == "lm")
        options.optimizer.algorithm = Algorithm::kLevenbergMarquardt;
      else if (value == "gn")
        options.optimizer.algorithm = Algorithm::kGaussNewton;
      else
        throw OptimizeUsageError("unknown --algorithm '" + value + "' (lm or gn)");
    } else if (arg == "--kernel") {
      if (value == "none")
        options.optimizer.kernel = RobustKernel::kNone;
      else if (value == "huber")
        options.optimizer.kernel = RobustKernel::kHuber;
      else if (value == "cauchy")
        options.optimizer.kernel = RobustKernel::kCauchy;
      else
        throw OptimizeUsageError("unknown --kernel '" + value + "' (none, huber or cauchy)");
    } else if (arg == "--kernel-width") {
      options.optimizer.kernel_width = ParseNumber(arg, value);
    } else if (arg == "--max-iterations") {
      const double n = ParseNumber(arg, value);
      if (n != static_cast<int>(n)) throw OptimizeUsageError("--max-iterations needs a whole number");
      options.optimizer.max_iterations = static_cast<int>(n);
    } else if (arg == "--tolerance") {
      options.optimizer.relative_chi_square_tolerance = ParseNumber(arg, value);
    } else {
      throw OptimizeUsageError("unknown option " + arg);
    }
  }
  if (options.in.empty()) throw OptimizeUsageError("optimize needs an input graph IN.g2o");
  if (options.out.empty()) throw OptimizeUsageError("optimize needs --out OUT.g2o");
  return options;
}

const char* Name(Algorithm algorithm) {
  return algorithm == Algorithm::kGaussNewton ? "gauss-newton" : "levenberg-marquardt";
}

const char* Name(RobustKernel kernel) {
  switch (kernel) {
    case RobustKernel::kNone:
      return "none";
    case RobustKernel::kHuber:
      return "huber";
    case RobustKernel::kCauchy:
      return "cauchy";
  }
  return "?";
}

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

int OptimizeCommand(int argc, char** argv, int first) {
  const Options options = Parse(argc, argv, first);
  const auto start = std::chrono::steady_clock::now();
  map_io::G2oFile file = map_io::ReadG2o(options.in);
  loop_closure::PoseGraph& graph = file.graph;
  const double read_seconds = SecondsSince(start);
  if (options.initialization == loop_closure::Initialization::kFile && !file.has_vertices)
    throw OptimizeUsageError("--init file: " + options.in + " has no VERTEX_SE2 lines (use lago, chain or tree)");
  // χ² at the file's poses; NaN (JSON null) when the file has none.
  const double file_chi_square = file.has_vertices ? loop_closure::ChiSquare(graph) : std::nan("");

  const auto init_start = std::chrono::steady_clock::now();
  loop_closure::Initialize(graph, options.initialization);
  const double init_seconds = SecondsSince(init_start);
  const loop_closure::OptimizationResult result = loop_closure::Optimize(graph, options.optimizer);
  const double solve_seconds = init_seconds + result.seconds;

  const auto write_start = std::chrono::steady_clock::now();
  map_io::WriteG2o(options.out, graph);
  const double write_seconds = SecondsSince(write_start);
  const std::string initialization = loop_closure::ToString(options.initialization);

  if (options.json) {
    JsonWriter json;
    json.BeginObject()
        .Field("graph", options.in)
        .Field("out", options.out)
        .Field("poses", graph.size())
        .Field("edges", graph.edges.size())
        .Field("vertices_in_file", file.has_vertices)
        .Field("initialization", initialization)
        .Field("algorithm", Name(options.optimizer.algorithm))
        .Field("kernel", Name(options.optimizer.kernel))
        .Field("kernel_width", options.optimizer.kernel_width)
        .Field("chi_square_file", file_chi_square)
        .Field("chi_square_initial", result.initial_chi_square)
        .Field("chi_square_final", result.final_chi_square)
        .Field("robust_chi_square_initial", result.initial_robust_chi_square)
        .Field("robust_chi_square_final", result.final_robust_chi_square)
        .Field("iterations", static_cast<std::size_t>(result.iterations))
        .Field("converged", result.converged)
        .Field("solver_failed", result.solver_failed)
        .Field("read_seconds", read_seconds)
        .Field("initialization_seconds", init_seconds)
        .Field("optimization_seconds", result.seconds)
        .Field("solve_seconds", solve_seconds)
        .Field("write_seconds", write_seconds)
        .Field("wall_seconds", SecondsSince(start))
        .EndObject();
    std::fputs(json.str().c_str(), stdout);
  } else {
    std::printf("%s: %zu poses, %zu edges, %s\n", options.in.c_str(), graph.size(), graph.edges.size(),
                file.has_vertices ? "poses in the file" : "no poses in the file");
    if (file.has_vertices) std::printf("chi2 of the file's poses  %.6g\n", file_chi_square);
    std::printf("initialisation %s          chi2 %.6g  (%.3f s)\n", initialization.c_str(), result.initial_chi_square,
                init_seconds);
    std::printf("%s, kernel %s: chi2 %.6g after %d iterations%s  (%.3f s)\n", Name(options.optimizer.algorithm),
                Name(options.optimizer.kernel), result.final_chi_square, result.iterations,
                result.converged ? ", converged" : ", NOT converged", result.seconds);
    if (options.optimizer.kernel != RobustKernel::kNone)
      std::printf("robust cost %.6g -> %.6g\n", result.initial_robust_chi_square, result.final_robust_chi_square);
    std::printf("wall %.3f s (read %.3f, initialise + optimise %.3f, write %.3f); wrote %s\n", SecondsSince(start),
                read_seconds, solve_seconds, write_seconds, options.out.c_str());
  }
  if (result.solver_failed) {
    std::fprintf(stderr, "raslam: error: the normal equations were not positive definite (is the graph connected?)\n");
    return 1;
  }
  if (!result.converged)
    std::fprintf(stderr, "raslam: warning: not converged within %d iterations\n", options.optimizer.max_iterations);
  return 0;
}

}  // namespace raslam::tool
