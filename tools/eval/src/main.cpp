// embody-eval: measures the body solver against captured motion (docs/accuracy.md).
//
//   embody-eval [--mode statue|seed|embody|match] [--db PATH... --db-exclude-subject NNN]
//               [--tick-hz HZ] [--json FILE] [--dump FILE.csv] CLIP.bvh...
#include <cmath>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "embody/eval/match_database.h"
#include "embody/eval/metrics.h"
#include "embody/eval/report.h"
#include "embody/eval/solve.h"
#include "embody/eval/statue.h"
#include "embody/mocap/bvh.h"
#include "embody/mocap/capture.h"

namespace {

constexpr const char* kUsage = R"(usage: embody-eval [options] CLIP.bvh|FOLDER...

Runs Embody's body solver on what a headset and two controllers would have reported during each
captured clip (head -> HMD at the eyes, wrists -> controllers), and compares the solved body with
the captured one joint by joint, in metres and world space. Prints one row per clip and the mean.
A FOLDER stands for the *.bvh files directly in it, sorted by name.

options:
  --mode statue|seed|embody|match
                      statue = no solver: the first tick's captured body carried rigidly under
                      the HMD's position and heading (the naive avatar, scored the same way);
                      seed = the paper's solver parameters (SolverParams::seed());
                      embody = ours (SolverParams::embody()); match = embody's upper body with
                      the match gait (SolverParams::match(), needs --db); default embody
  --db PATH           a clip (BVH) or a folder of clips for the match gait's database; repeat
  --db-exclude-subject NNN
                      leave that subject's clips (cc_NNN_*, cmuNNN_*) out of the database; repeat.
                      Held-out figures need every evaluated clip's subject excluded (a warning
                      says when one is not)
  --db-weights FILE.json
                      the database's feature group weights by name (head_height, head_velocity,
                      yaw_rate, hands, hand_velocity, feet; each 1 by default)
  --tick-hz HZ        solver tick rate; the capture is resampled to it (default 60)
  --body calibrated|measured
                      the avatar's body: calibrated = the default humanoid scaled to the eye
                      height of the clip's first second, as a headset calibrates (default);
                      measured = the captured subject's own bone lengths and upright height, as
                      the learned methods are scored with each subject's body shape
  --params FILE.json  override fields of the mode's preset by name, e.g. {"gait_swing_share": 0.7}
                      (SolverParams' member names; numbers and true/false)
  --print-params      print the effective solver parameters (the mode's preset with --params
                      applied) as JSON and exit
  --json FILE         write every metric of every clip, and the means, as JSON
  --dump FILE.csv     write, per tick, the world position of every compared joint of the captured
                      and the solved body (enough to recompute every metric)
  --help              print this and exit

Clips are BVH files with CMU MB, MAX or CC3 joint names (data/mocap/README.md); units (m, cm, CMU
units) and a converter's T-pose at frame 0 are detected. Metrics: docs/accuracy.md.
exit status: 0 all clips evaluated, 1 some clip failed (the others are still reported), 2 bad usage
)";

int usage_error(const std::string& message) {
  std::cerr << "embody-eval: " << message << "\n(run embody-eval --help for usage)\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace embody::eval;
  std::string mode = "embody";
  std::string body = "calibrated";
  double tick_hz = 60.0;
  std::string json_path, dump_path, params_path, db_weights_path;
  bool print_params = false;
  std::vector<std::string> files, db_paths, db_excluded;
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    // The option's value, or nullptr when the command line ends after the option.
    const auto value = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
    if (arg == "--help" || arg == "-h") {
      std::cout << kUsage;
      return 0;
    } else if (arg == "--mode") {
      const char* v = value();
      if (v == nullptr || (std::string_view(v) != "statue" && std::string_view(v) != "seed" &&
                           std::string_view(v) != "embody" && std::string_view(v) != "match")) {
        return usage_error("--mode takes statue, seed, embody or match");
      }
      mode = v;
    } else if (arg == "--db") {
      const char* v = value();
      if (v == nullptr) {
        return usage_error("--db takes a clip or a folder");
      }
      db_paths.emplace_back(v);
    } else if (arg == "--db-weights") {
      const char* v = value();
      if (v == nullptr) {
        return usage_error("--db-weights takes a JSON file name");
      }
      db_weights_path = v;
    } else if (arg == "--db-exclude-subject") {
      const char* v = value();
      if (v == nullptr) {
        return usage_error("--db-exclude-subject takes a subject number (e.g. 007)");
      }
      db_excluded.emplace_back(v);
    } else if (arg == "--body") {
      const char* v = value();
      if (v == nullptr ||
          (std::string_view(v) != "calibrated" && std::string_view(v) != "measured")) {
        return usage_error("--body takes calibrated or measured");
      }
      body = v;
    } else if (arg == "--tick-hz") {
      const char* v = value();
      char* end = nullptr;
      tick_hz = v == nullptr ? 0.0 : std::strtod(v, &end);
      if (v == nullptr || end == v || *end != '\0' || !(tick_hz >= 10.0 && tick_hz <= 1000.0)) {
        return usage_error("--tick-hz takes a rate in Hz between 10 and 1000");
      }
    } else if (arg == "--json") {
      const char* v = value();
      if (v == nullptr) {
        return usage_error("--json takes a file name");
      }
      json_path = v;
    } else if (arg == "--print-params") {
      print_params = true;
    } else if (arg == "--params") {
      const char* v = value();
      if (v == nullptr) {
        return usage_error("--params takes a JSON file name");
      }
      params_path = v;
    } else if (arg == "--dump") {
      const char* v = value();
      if (v == nullptr) {
        return usage_error("--dump takes a file name");
      }
      dump_path = v;
    } else if (arg.size() > 1 && arg[0] == '-') {
      return usage_error("unknown option '" + std::string(arg) + "'");
    } else {
      files.emplace_back(arg);
    }
  }

  const bool statue = mode == "statue";
  if (statue && (!params_path.empty() || print_params || body != "calibrated")) {
    return usage_error(
        "--mode statue runs no solver: --params, --print-params and --body do not "
        "apply");
  }
  const SolverMode solver_mode = mode == "seed"    ? SolverMode::kSeed
                                 : mode == "match" ? SolverMode::kMatch
                                                   : SolverMode::kEmbody;
  embody::core::SolverParams params = params_for(solver_mode);
  if (!params_path.empty()) {
    std::ifstream in(params_path);
    const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    if (!in && !in.eof()) {
      std::cerr << "embody-eval: cannot read " << params_path << "\n";
      return 2;
    }
    try {
      apply_params_json(text, params);
    } catch (const std::exception& e) {
      std::cerr << "embody-eval: " << params_path << ": " << e.what() << "\n";
      return 2;
    }
    mode += "+params";
  }
  if (print_params) {
    std::cout << params_json(params) << "\n";
    return 0;
  }
  {
    // A folder stands for its clips (as --db takes one).
    std::vector<std::string> clips;
    for (const std::string& path : files) {
      std::error_code error;
      if (!std::filesystem::is_directory(path, error)) {
        clips.push_back(path);
        continue;
      }
      const std::vector<std::string> in_folder = list_bvh_files(path);
      if (in_folder.empty()) {
        return usage_error("the folder " + path + " holds no .bvh clip");
      }
      clips.insert(clips.end(), in_folder.begin(), in_folder.end());
    }
    files = std::move(clips);
  }
  if (files.empty()) {
    return usage_error("no clip given");
  }
  if (body == "measured") {
    mode += ", measured body";
  }
  CaptureOptions options;
  options.tick_hz = tick_hz;
  embody::core::MotionDatabaseStorage database;
  if (params.gait_mode == embody::core::GaitMode::match) {
    if (db_paths.empty()) {
      return usage_error("--mode match needs --db");
    }
    std::vector<std::string> used;
    try {
      embody::core::MatchFeatureWeights weights;
      if (!db_weights_path.empty()) {
        std::ifstream in(db_weights_path);
        const std::string text{std::istreambuf_iterator<char>(in),
                               std::istreambuf_iterator<char>()};
        weights = match_weights_json(text);
      }
      database = build_motion_database(db_paths, db_excluded, tick_hz, weights, &used);
    } catch (const std::exception& e) {
      std::cerr << "embody-eval: database: " << e.what() << "\n";
      return 2;
    }
    std::cerr << "embody-eval: match database: " << used.size() << " clips, "
              << database.poses.size() << " frames, " << database.bytes() << " bytes, search space "
              << embody::core::kMatchSearchDims << " dimensions keeping "
              << std::lround(100.0 * database.search_variance_kept) << " % of the variance\n";
    for (const std::string& path : files) {
      for (const std::string& clip : used) {
        if (subject_of(clip) == subject_of(path)) {
          std::cerr << "embody-eval: warning: " << path << "'s subject " << subject_of(path)
                    << " is in the database (not a held-out figure)\n";
          break;
        }
      }
    }
    mode += db_excluded.empty() ? ", database of every --db clip" : ", database without subject";
    for (const std::string& s : db_excluded) {
      mode += " " + s;
    }
  }
  const embody::core::MotionDatabase database_view = database.view();
  std::vector<ClipResult> results;
  bool failed = false;
  for (const std::string& path : files) {
    std::string name = path.substr(path.find_last_of('/') + 1);
    if (name.size() > 4 && name.ends_with(".bvh")) {
      name.resize(name.size() - 4);
    }
    try {
      const Capture capture = load_capture(read_bvh_file(path), path, options);
      ClipResult result;
      result.name = name;
      result.info = capture.info;
      result.eye_height_m = capture.eye_height_m;
      result.captured = capture.joints;
      result.tracking = capture.tracking;
      result.solved =
          statue ? statue_capture(capture)
                 : solve_capture(capture, params,
                                 body == "measured" ? BodyModel::kMeasured : BodyModel::kCalibrated,
                                 database.poses.empty() ? nullptr : &database_view);
      result.metrics = compute_metrics(result.captured, result.solved, tick_hz);
      results.push_back(std::move(result));
    } catch (const std::exception& e) {
      std::cerr << "embody-eval: " << e.what() << "\n";
      failed = true;
    }
  }

  print_table(std::cout, results, mode, tick_hz);
  if (!json_path.empty()) {
    std::ofstream out(json_path);
    out << results_json(results, mode, tick_hz).dump(2) << '\n';
    if (!out) {
      std::cerr << "embody-eval: cannot write " << json_path << "\n";
      failed = true;
    }
  }
  if (!dump_path.empty()) {
    std::ofstream out(dump_path);
    write_dump(out, results, tick_hz);
    if (!out) {
      std::cerr << "embody-eval: cannot write " << dump_path << "\n";
      failed = true;
    }
  }
  return failed ? 1 : 0;
}
