// `couav experiment` end to end through the embedded services: a small plan of one's own runs,
// its files are complete and atomic, and an interrupted or damaged experiment resumes from its
// completed units without redoing them, with the same results.
#include "couav/cli/experiment.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "couav/cli/process.hpp"
#include "couav/util/files.hpp"

namespace fs = std::filesystem;

namespace {

int run_experiment(const std::vector<std::string>& args, std::string& output) {
  std::vector<std::string_view> views = {"experiment"};
  for (const auto& a : args) views.emplace_back(a);
  std::ostringstream out;
  std::ostringstream err;
  const int code = couav::cli::experiment_command(views, out, err);
  output = out.str() + err.str();
  return code;
}

// Learners small enough that a unit trains in seconds, after `args`.
std::vector<std::string> with_small_learners(std::vector<std::string> args) {
  for (const char* s : {"rl.hidden_units=16", "rl.warmup_transitions=8", "rl.batch_size=8"}) {
    args.emplace_back("--set");
    args.emplace_back(s);
  }
  return args;
}

fs::path fresh_dir(const std::string& name) {
  fs::path dir =
      fs::temp_directory_path() / ("couav-exp-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

}  // namespace

TEST(Experiment, APlanOfOnesOwnRunsAndResumesFromItsCompletedUnits) {
  const fs::path dir = fresh_dir("plan");
  const fs::path plan = dir / "small.yaml";
  std::ofstream(plan) << "name: small\n"
                         "eval_episodes: 2\n"
                         "gap_instances: 2\n"
                         "gap_train_episodes: 1\n"
                         "units:\n"
                         "  - {method: rnd, scale: 20}\n"
                         "  - {method: greedy, scale: 20}\n"
                         "  - {method: masac, scale: 20, train_episodes: 1, eval_episodes: 1}\n";
  const std::vector<std::string> args = with_small_learners(
      {"--plan", plan.string(), "--results", (dir / "results").string(), "--no-report", "--quiet"});
  std::string output;
  ASSERT_EQ(run_experiment(args, output), 0) << output;
  const fs::path run = dir / "results" / "small";
  const std::string metrics = couav::util::read_file(run / "metrics.csv");
  // Header + (2 + 2 + 2 rounds) x metrics per round; every unit's rounds are there once.
  EXPECT_EQ(metrics.rfind("run_id,unit,method,scale,variant,seed,episode,phase,metric,value\n", 0),
            0U);
  EXPECT_NE(metrics.find("small,rnd@20,rnd,20,default,"), std::string::npos);
  EXPECT_NE(metrics.find(",masac@20,masac,20,default,1,0,train,average_reward,"),
            std::string::npos);
  EXPECT_TRUE(fs::exists(run / "models" / "masac_20" / "station_3.ckpt"));
  // The CPU kind, on which bit-for-bit agreement of training runs depends (libtorch's kernels).
  // The folder's format, which the report checks (and reads: the report below is written).
  EXPECT_EQ(couav::util::read_file(run / "format.txt"), "couav results format 1\n");
  const std::string versions = couav::util::read_file(run / "versions.txt");
  EXPECT_NE(versions.find("\ncpu "), std::string::npos) << versions;
  EXPECT_NE(versions.find("avx"), std::string::npos) << versions;
  // Each unit's provenance: its start, with the commit and the security mode it ran with.
  const std::string timeline = couav::util::read_file(run / "timeline.csv");
  for (const char* unit : {"\nsmall,rnd@20,rnd,20,default,", "\nsmall,greedy@20,greedy,20,default,",
                           "\nsmall,masac@20,masac,20,default,"}) {
    const auto at = timeline.find(unit);
    ASSERT_NE(at, std::string::npos) << unit << " in\n" << timeline;
    const std::string row = timeline.substr(at + 1, timeline.find('\n', at + 1) - at - 1);
    EXPECT_NE(row.find(",fleet_sim,start,"), std::string::npos) << row;
    EXPECT_NE(row.find("security=dds-open+grpc-plaintext"), std::string::npos) << row;
  }
  // The method table the report reads (it keeps no list of its own).
  const std::string methods = couav::util::read_file(run / "methods.csv");
  EXPECT_EQ(methods.rfind("name,label,learns,distributed,in_paper\ncouav-pro,CoUAV-Pro,1,1,1\n", 0),
            0U)
      << methods;
  EXPECT_NE(methods.find("\nsac,SAC,1,0,1\n"), std::string::npos) << methods;
  EXPECT_NE(methods.find("\nalns-reward,ALNS (reward),0,0,0\n"), std::string::npos) << methods;
  // The MILP optimum bounds every method on the small instances, the trained MASACs included:
  // the one trained on the small instances (in distribution, a unit of its own) and the one
  // trained at |Tk| = 20 (transfer), each row saying which.
  EXPECT_TRUE(fs::exists(run / "models" / "masac_12_small-instances" / "station_3.ckpt"));
  std::istringstream gaps(couav::util::read_file(run / "gaps.csv"));
  std::string line;
  std::getline(gaps, line);
  EXPECT_EQ(line, "instance,seed,tasks,uavs,method,objective,optimum,gap_percent,unit,training");
  std::set<std::string> rows;
  while (std::getline(gaps, line)) {
    std::vector<std::string> fields;
    std::istringstream row(line);
    for (std::string f; std::getline(row, f, ',');) fields.push_back(f);
    ASSERT_EQ(fields.size(), 10U) << line;
    EXPECT_GE(std::stod(fields[7]), -1e-6) << line;
    rows.insert(fields[4] + " " + fields[8] + " " + fields[9]);
  }
  EXPECT_EQ(rows, (std::set<std::string>{"alns  none", "ga  none", "greedy  none", "rnd  none",
                                         "masac masac@20 transfer",
                                         "masac masac@12:small-instances in-distribution"}));

  // Damage one unit's results, as a crash in the middle of writing would (a partial file): it
  // is detected and redone, the others are kept, and the results are the same.
  std::ofstream(run / "units" / "greedy_20.metrics.csv", std::ios::trunc) << "small,greedy@20,gre";
  ASSERT_EQ(run_experiment(args, output), 0) << output;
  EXPECT_NE(output.find("rnd@20: done before, kept"), std::string::npos) << output;
  EXPECT_NE(output.find("masac@20: done before, kept"), std::string::npos) << output;
  EXPECT_NE(output.find("greedy@20: its files do not match their checksums"), std::string::npos)
      << output;
  EXPECT_EQ(couav::util::read_file(run / "metrics.csv"), metrics);

  // Another plan into the same run id is refused, not mixed in.
  std::ofstream(plan, std::ios::app) << "  - {method: ga, scale: 20}\n";
  EXPECT_NE(run_experiment(args, output), 0);
  EXPECT_NE(output.find("another plan"), std::string::npos) << output;
  fs::remove_all(dir);
}

// Several training seeds on --jobs threads: each learner is trained once per seed (its own unit,
// its own seed in the files), what does not train runs once, and the files are byte for byte
// those of the same plan run one unit at a time (two units at once share the process, never
// their services or DDS domain). That every seed is evaluated on the base seed's scenarios is
// checked where it is decided
// (LockstepCores.EvaluationScenariosFollowTheEvalSeedNotTheTrainingSeed).
TEST(Experiment, SeedsRunInParallelGiveTheFilesOfOneAtATime) {
  const fs::path dir = fresh_dir("seeds");
  const fs::path plan = dir / "seeds.yaml";
  std::ofstream(plan) << "name: seeds\n"
                         "eval_episodes: 2\n"
                         "train_episodes: 2\n"
                         "seeds: [1, 2]\n"
                         "units:\n"
                         "  - {method: greedy, scale: 20}\n"
                         "  - {method: masac, scale: 20}\n"
                         "  - {method: dqn, scale: 20}\n";
  auto args = [&](const std::string& results, const std::string& jobs) {
    return with_small_learners(
        {"--plan", plan.string(), "--results", results, "--jobs", jobs, "--no-report", "--quiet"});
  };
  std::string output;
  ASSERT_EQ(run_experiment(args((dir / "one").string(), "1"), output), 0) << output;
  ASSERT_EQ(run_experiment(args((dir / "two").string(), "2"), output), 0) << output;
  EXPECT_NE(output.find("2 at a time"), std::string::npos) << output;
  const std::string metrics = couav::util::read_file(dir / "one" / "seeds" / "metrics.csv");
  EXPECT_EQ(couav::util::read_file(dir / "two" / "seeds" / "metrics.csv"), metrics);
  EXPECT_EQ(couav::util::read_file(dir / "two" / "seeds" / "training_curves.csv"),
            couav::util::read_file(dir / "one" / "seeds" / "training_curves.csv"));
  // Units: greedy once, each learner once per seed.
  const std::string units = couav::util::read_file(dir / "two" / "seeds" / "units.csv");
  for (const char* id : {"greedy@20,greedy,20,default,0,", "masac@20/seed1,masac,20,default,1,",
                         "masac@20/seed2,masac,20,default,2,", "dqn@20/seed1,dqn,20,default,1,",
                         "dqn@20/seed2,dqn,20,default,2,"}) {
    EXPECT_NE(units.find(id), std::string::npos) << id << " in\n" << units;
  }
  // The two seeds trained differently: the same first training round's reward in both would
  // mean seed 2 replayed seed 1.
  auto value_of = [&](const std::string& key) {
    const auto at = metrics.find(key);
    if (at == std::string::npos) return std::string("absent: ") + key;
    return metrics.substr(at + key.size(), metrics.find('\n', at) - at - key.size());
  };
  EXPECT_NE(value_of(",masac@20/seed1,masac,20,default,1,0,train,average_reward,"),
            value_of(",masac@20/seed2,masac,20,default,2,0,train,average_reward,"));
  EXPECT_EQ(value_of(",dqn@20/seed2,dqn,20,default,2,1,eval,average_reward,").rfind("absent", 0),
            std::string::npos);
  fs::remove_all(dir);
}

TEST(Experiment, BadPlansAreRejectedWithTheFileLineAndKey) {
  const fs::path dir = fresh_dir("bad");
  const fs::path plan = dir / "bad.yaml";
  std::ofstream(plan) << "name: bad\nunits:\n  - {method: rnd, scale: 20}\n  - {methd: rnd}\n";
  std::string output;
  EXPECT_NE(
      run_experiment({"--plan", plan.string(), "--results", dir.string(), "--no-report"}, output),
      0);
  EXPECT_NE(output.find("bad.yaml:4"), std::string::npos) << output;
  EXPECT_NE(output.find("methd"), std::string::npos) << output;
  EXPECT_NE(run_experiment({"--preset", "nonesuch"}, output), 0);
  EXPECT_NE(output.find("unknown preset"), std::string::npos) << output;
  // Seed 0 would make every unit evaluate on its own scenarios (eval_seed 0 = the run's seed).
  EXPECT_NE(run_experiment({"--preset", "quickstart", "--results", dir.string(), "--set", "seed=0",
                            "--no-report"},
                           output),
            0);
  EXPECT_NE(output.find("seed: 0"), std::string::npos) << output;
  EXPECT_NE(run_experiment({"--preset", "quickstart", "--jobs", "65"}, output), 0);
  EXPECT_NE(output.find("--jobs"), std::string::npos) << output;
  fs::remove_all(dir);
}

// The report script and the version probes are started without a shell: a results folder's
// name with a quote and a command in it reaches the program as one argument, and runs nothing.
TEST(Process, ArgumentsReachTheProgramAsTheyAreWithoutAShell) {
  namespace fs = std::filesystem;
  const fs::path marker =
      fs::temp_directory_path() / ("couav-injected-" + std::to_string(::getpid()));
  const std::string hostile = "results/a'b; touch " + marker.string() + "; echo '";
  const auto echoed = couav::cli::run_process({"/bin/echo", hostile}, true, true);
  EXPECT_EQ(echoed.exit_code, 0);
  EXPECT_EQ(echoed.out, hostile + "\n");
  EXPECT_FALSE(fs::exists(marker));
  EXPECT_EQ(couav::cli::run_process({"/bin/false"}, true, true).exit_code, 1);
  EXPECT_EQ(couav::cli::run_process({"/no/such/program"}, true, true).exit_code, -1);
}
