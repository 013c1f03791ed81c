// embody-eval end to end: a tiny MB-named BVH written here, bad files, usage errors.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <nlohmann/json.hpp>

#include "tiny_bvh.h"

namespace {

namespace fs = std::filesystem;

struct CliRun {
  int status = -1;
  std::string output;  // stdout and stderr
};

CliRun run(const std::string& args) {
  const std::string command = std::string(EMBODY_EVAL_BINARY) + " " + args + " 2>&1";
  CliRun result;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) {
    return result;
  }
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) {
    result.output += buffer;
  }
  const int status = pclose(pipe);
  result.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

class EvalCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        fs::temp_directory_path() /
        ("embody-eval-test-" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
         "-" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const fs::path path = dir_ / name;
    std::ofstream(path) << text;
    return path.string();
  }
  fs::path dir_;
};

TEST_F(EvalCli, EvaluatesATinyMbNamedClipAndWritesJsonAndDump) {
  const std::string clip =
      write("tiny_mb.bvh", embody::mocap::testing::mb_clip_with_tpose(240, 0.0));
  const std::string json = (dir_ / "out.json").string();
  const std::string dump = (dir_ / "out.csv").string();
  const CliRun r = run("--mode seed --json " + json + " --dump " + dump + " " + clip);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("tiny_mb"), std::string::npos) << r.output;
  std::ifstream in(json);
  const nlohmann::json doc = nlohmann::json::parse(in);
  ASSERT_EQ(doc["clips"].size(), 1u);
  EXPECT_EQ(doc["mode"], "seed");
  EXPECT_EQ(doc["clips"][0]["scheme"], "MB");
  EXPECT_EQ(doc["clips"][0]["unit"], "CMU units");
  EXPECT_EQ(doc["clips"][0]["dropped_tpose"], true);
  const double mpjpe = doc["clips"][0]["metrics"]["mpjpe_all_cm"];
  EXPECT_GT(mpjpe, 0.0);
  EXPECT_LT(mpjpe, 30.0);  // a standing body: the solver is near it
  std::ifstream csv(dump);
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("clip,tick,t_s,cap_pelvis_x,", 0), 0u);
  // The solver's input follows the joints: HMD and controllers, position and quaternion.
  EXPECT_NE(header.find(",sol_rightWrist_z,hmd_x,hmd_y,hmd_z,hmd_qw,"), std::string::npos);
  EXPECT_TRUE(header.ends_with(",right_qx,right_qy,right_qz")) << header;
  const auto fields = [](const std::string& s) { return std::count(s.begin(), s.end(), ',') + 1; };
  std::size_t rows = 0;
  while (std::getline(csv, line)) {
    ++rows;
    EXPECT_EQ(fields(line), fields(header)) << "row " << rows;
  }
  EXPECT_EQ(rows, 120u);  // 239 intervals at 120 fps -> 120 ticks at 60 Hz
}

TEST_F(EvalCli, ScoresTheStatueWithTheSameMetricsAndRefusesSolverOptionsForIt) {
  const std::string clip =
      write("tiny_mb.bvh", embody::mocap::testing::mb_clip_with_tpose(240, 0.0));
  const std::string json = (dir_ / "statue.json").string();
  const CliRun r = run("--mode statue --json " + json + " " + clip);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("mode statue"), std::string::npos) << r.output;
  std::ifstream in(json);
  const nlohmann::json doc = nlohmann::json::parse(in);
  ASSERT_EQ(doc["clips"].size(), 1u);
  const nlohmann::json& m = doc["clips"][0]["metrics"];
  // The tiny clip barely moves: the statue (its own first tick) is close to it, and never steps.
  EXPECT_LT(m["mpjpe_lower_cm"].get<double>(), 5.0) << m;
  EXPECT_EQ(m["steps_solved"], 0);
  EXPECT_EQ(m["cadence_solved_spm"], 0.0);
  EXPECT_TRUE(m.contains("foot_slide_solved_cm_s")) << m;
  EXPECT_TRUE(m.contains("skate_at_captured_contact_cm_s")) << m;
  EXPECT_EQ(run("--mode statue --params x.json " + clip).status, 2);
  EXPECT_EQ(run("--mode statue --body measured " + clip).status, 2);
}

TEST_F(EvalCli, ReportsABadFileAndStillEvaluatesTheOthers) {
  const std::string good = write("good.bvh", embody::mocap::testing::mb_clip_with_tpose(120, 0.0));
  const std::string bad = write("bad.bvh", "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n");
  const CliRun r = run(bad + " " + good + " /nonexistent/missing.bvh");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("bad.bvh:4: unexpected end of file, expected OFFSET z"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("/nonexistent/missing.bvh: cannot open the file"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("good "), std::string::npos) << r.output;
}

TEST_F(EvalCli, AFolderStandsForItsClipsInNameOrder) {
  fs::create_directories(dir_ / "clips");
  write("clips/b_second.bvh", embody::mocap::testing::mb_clip_with_tpose(120, 0.0));
  write("clips/a_first.bvh", embody::mocap::testing::mb_clip_with_tpose(120, 0.0));
  write("clips/notes.txt", "not a clip");
  const CliRun r = run("--mode seed " + (dir_ / "clips").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const std::size_t first = r.output.find("a_first ");
  const std::size_t second = r.output.find("b_second ");
  ASSERT_NE(first, std::string::npos) << r.output;
  ASSERT_NE(second, std::string::npos) << r.output;
  EXPECT_LT(first, second) << r.output;
  EXPECT_NE(r.output.find("2 clips"), std::string::npos) << r.output;

  fs::create_directories(dir_ / "empty");
  const CliRun empty = run((dir_ / "empty").string());
  EXPECT_EQ(empty.status, 2) << empty.output;
  EXPECT_NE(empty.output.find("holds no .bvh clip"), std::string::npos) << empty.output;
}

TEST_F(EvalCli, RejectsBadUsage) {
  EXPECT_EQ(run("").status, 2);
  EXPECT_EQ(run("--mode fast x.bvh").status, 2);
  EXPECT_EQ(run("--tick-hz 0 x.bvh").status, 2);
  EXPECT_EQ(run("--frobnicate x.bvh").status, 2);
  EXPECT_EQ(run("--body tall x.bvh").status, 2);
  const CliRun help = run("--help");
  EXPECT_EQ(help.status, 0);
  EXPECT_NE(help.output.find("--mode statue|seed|embody"), std::string::npos);
}

TEST_F(EvalCli, RunsAtAnotherTickRate) {
  const std::string clip =
      write("tiny_mb.bvh", embody::mocap::testing::mb_clip_with_tpose(240, 0.0));
  const std::string dump = (dir_ / "out.csv").string();
  const CliRun r = run("--tick-hz 90 --dump " + dump + " " + clip);
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream csv(dump);
  std::string line;
  std::size_t rows = 0;
  while (std::getline(csv, line)) {
    ++rows;
  }
  EXPECT_EQ(rows, 1u + 180u);  // header + floor(239 / 120 * 90) + 1 ticks
}

TEST_F(EvalCli, ParamsFileOverridesThePresetByFieldName) {
  const std::string params = write("p.json", R"({"gait_swing_share": 0.7, "step_easing": false})");
  const CliRun printed = run("--params " + params + " --print-params");
  ASSERT_EQ(printed.status, 0) << printed.output;
  const nlohmann::json doc = nlohmann::json::parse(printed.output);
  EXPECT_DOUBLE_EQ(doc["gait_swing_share"].get<double>(), 0.7);
  EXPECT_EQ(doc["step_easing"], false);
  // The rest is the embody preset: printing it and reading it back changes nothing.
  const std::string all = write("all.json", printed.output);
  const CliRun again = run("--params " + all + " --print-params");
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_EQ(nlohmann::json::parse(again.output), doc);
  // And the override reaches the solver: the tiny clip's table names the mode.
  const std::string clip =
      write("tiny_mb.bvh", embody::mocap::testing::mb_clip_with_tpose(240, 0.0));
  const CliRun solved = run("--params " + params + " " + clip);
  ASSERT_EQ(solved.status, 0) << solved.output;
  EXPECT_NE(solved.output.find("mode embody+params"), std::string::npos) << solved.output;
}

TEST_F(EvalCli, MeasuredBodyIsNamedInTheTableAndSolvesTheClip) {
  const std::string clip =
      write("tiny_mb.bvh", embody::mocap::testing::mb_clip_with_tpose(240, 0.0));
  const std::string json = (dir_ / "out.json").string();
  const CliRun r = run("--body measured --json " + json + " " + clip);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("mode embody, measured body"), std::string::npos) << r.output;
  std::ifstream in(json);
  const nlohmann::json doc = nlohmann::json::parse(in);
  EXPECT_EQ(doc["mode"], "embody, measured body");
  // Standing still on its own straight legs, the solved body is within a few cm of the captured.
  EXPECT_LT(doc["mean"]["mpjpe_lower_cm"].get<double>(), 5.0) << doc["mean"].dump();
}

TEST_F(EvalCli, ParamsFileErrorsNameTheField) {
  const auto fails_with = [&](const std::string& json, const std::string& message) {
    const CliRun r = run("--params " + write("bad.json", json) + " --print-params");
    EXPECT_EQ(r.status, 2) << json;
    EXPECT_NE(r.output.find(message), std::string::npos) << r.output;
  };
  fails_with(R"({"gait_swing_sahre": 0.7})", "unknown solver parameter 'gait_swing_sahre'");
  fails_with(R"({"gait_swing_share": "fast"})", "'gait_swing_share' takes a number");
  fails_with(R"({"step_easing": 1})", "'step_easing' takes true or false");
  fails_with(R"({"gait_swing_share": 1.5})", "invalid: out_of_range");
  fails_with(R"([1, 2])", "must be a JSON object");
  EXPECT_EQ(run("--params").status, 2);
}

}  // namespace
