// The benchmarks' harness: every workload is timed against a fixed reference kernel in the same
// process, pair by pair (reference batch, workload batch, alternating which goes first), and the
// figure is the median of the per-pair ratios with its spread. A machine that slows down for a
// while slows both halves of a pair alike, so the ratio holds still where absolute times swing.
//
// The same kernels also run under callgrind (`--callgrind`): each kernel's measured part is run a
// fixed number of times with collection switched on only around it, and its instruction count is
// dumped under the kernel's name. bench/callgrind_gate.py reads the counts and compares them with
// the committed baseline (bench/callgrind_baseline.json): counts repeat exactly run to run, so a
// regression there is never noise.
//
// Contract for a kernel: `run(meter, n)` performs n iterations of its workload and brackets the
// part to be measured with meter.start() / meter.stop() (setup such as a world reset stays
// outside). A kernel must do the same work every time it is called with the same n.
#pragma once

#include <valgrind/callgrind.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <iostream>
#include <limits>
#include <map>
#include <regex>
#include <string>
#include <string_view>
#include <vector>

#include "couav/cli/command_line.hpp"
#include "couav/config/config.hpp"
#include "couav/world/scenario.hpp"

namespace couav::bench {

/// Accumulates the measured time of a kernel and switches callgrind's collection on and off.
class Meter {
 public:
  explicit Meter(bool counting) : counting_(counting) {}
  void start() {
    if (counting_) CALLGRIND_TOGGLE_COLLECT;
    begin_ = std::chrono::steady_clock::now();
  }
  void stop() {
    const auto end = std::chrono::steady_clock::now();
    if (counting_) CALLGRIND_TOGGLE_COLLECT;
    seconds_ += std::chrono::duration<double>(end - begin_).count();
  }
  [[nodiscard]] double seconds() const { return seconds_; }

 private:
  bool counting_;
  double seconds_ = 0.0;
  std::chrono::steady_clock::time_point begin_;
};

struct Kernel {
  std::string name;
  std::string what;                      // one line for the table
  std::function<void(Meter&, int)> run;  // n iterations, measured part inside start/stop
  int callgrind_iterations = 1;          // how many iterations the instruction count covers
  int min_batch = 1;  // iterations per timed batch at least: a kernel that cycles through
                      // scenarios of very different cost sets its cycle, so every batch is alike
};

/// A kernel whose every iteration is measured whole.
inline std::function<void(Meter&, int)> whole(std::function<void()> iteration) {
  return [iteration = std::move(iteration)](Meter& meter, int n) {
    meter.start();
    for (int i = 0; i < n; ++i) iteration();
    meter.stop();
  };
}

/// The fixed reference kernel shared by every benchmark program: a 170 x 170 Euclidean distance
/// matrix over the task sites of one scenario (plain arithmetic and memory, nothing of couav's
/// logic, so it does not move when the code under test changes).
inline Kernel reference_kernel() {
  config::Config cfg;
  cfg.world.num_tasks = 170;
  auto scenario = std::make_shared<world::Scenario>(world::generate_scenario(cfg, 1));
  auto matrix = std::make_shared<std::vector<double>>(170 * 170);
  return {"Reference", "170 x 170 distance matrix (fixed kernel)", whole([scenario, matrix] {
            for (std::size_t i = 0; i < 170; ++i) {
              for (std::size_t j = 0; j < 170; ++j) {
                (*matrix)[i * 170 + j] =
                    (scenario->tasks[i].position - scenario->tasks[j].position).norm();
              }
            }
            asm volatile("" : : "r"(matrix->data()) : "memory");
          }),
          20};
}

struct PairStats {
  std::string name;
  double reference_us = 0.0;  // median per iteration over the pairs
  double workload_us = 0.0;
  double ratio = 0.0;  // median of the per-pair ratios
  double ratio_q1 = 0.0, ratio_q3 = 0.0, ratio_min = 0.0, ratio_max = 0.0;
  int iterations = 0;  // per workload batch
};

inline double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const auto hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

/// Iterations of `kernel` that take about `seconds` (at least 1).
inline int calibrate(const Kernel& kernel, double seconds) {
  int n = 1;
  for (;;) {
    Meter meter(false);
    kernel.run(meter, n);
    if (meter.seconds() >= seconds / 4 || n >= (1 << 24)) {
      const double per = meter.seconds() / n;
      return std::max(1, static_cast<int>(std::lround(seconds / std::max(per, 1e-12))));
    }
    n *= 4;
  }
}

/// Runs `kernel` for about `seconds` untimed: allocator arenas, BLAS buffers and caches reach
/// their steady state first (a SAC update runs 30 % slower over its first thirty calls).
inline void warm_up(const Kernel& kernel, double seconds) {
  double spent = 0.0;
  while (spent < seconds) {
    Meter meter(false);
    kernel.run(meter, 1);
    spent += meter.seconds();
  }
}

/// Times every workload against `reference` over `pairs` pairs of batches of about `batch_s`
/// each, after warming all up. The pairs go round robin over the workloads (pair 1 of every
/// kernel, then pair 2, ...), so each kernel's pairs spread over the whole run: a slow spell of
/// the machine (seconds long on this shared VM) then touches a few pairs of every kernel instead
/// of all the pairs of one, and the median of the per-pair ratios does not see it.
inline std::vector<PairStats> interleave(const Kernel& reference,
                                         const std::vector<Kernel>& workloads, int pairs,
                                         double batch_s, double warmup_s) {
  warm_up(reference, warmup_s);
  for (const auto& w : workloads) warm_up(w, warmup_s);
  const int n_ref = calibrate(reference, batch_s);
  std::vector<int> n_work;
  for (const auto& w : workloads) n_work.push_back(std::max(w.min_batch, calibrate(w, batch_s)));
  const std::size_t k = workloads.size();
  std::vector<std::vector<double>> ratios(k), ref_us(k), work_us(k);
  for (int p = 0; p < pairs; ++p) {
    for (std::size_t i = 0; i < k; ++i) {
      Meter ref(false), work(false);
      if ((p + static_cast<int>(i)) % 2 == 0) {
        reference.run(ref, n_ref);
        workloads[i].run(work, n_work[i]);
      } else {
        workloads[i].run(work, n_work[i]);
        reference.run(ref, n_ref);
      }
      const double r = ref.seconds() / n_ref, w = work.seconds() / n_work[i];
      ref_us[i].push_back(r * 1e6);
      work_us[i].push_back(w * 1e6);
      ratios[i].push_back(w / r);
    }
  }
  std::vector<PairStats> rows;
  for (std::size_t i = 0; i < k; ++i) {
    rows.push_back({workloads[i].name, quantile(ref_us[i], 0.5), quantile(work_us[i], 0.5),
                    quantile(ratios[i], 0.5), quantile(ratios[i], 0.25), quantile(ratios[i], 0.75),
                    quantile(ratios[i], 0.0), quantile(ratios[i], 1.0), n_work[i]});
  }
  return rows;
}

/// Runs every kernel's callgrind iterations once, collection on only inside the kernel's
/// measured part, and dumps the count under the kernel's name (run under
/// `valgrind --tool=callgrind --collect-atstart=no`). A warm-up call outside collection first,
/// so that one-time allocations and lazy initialisation are not counted.
inline void count_instructions(const std::vector<Kernel>& kernels) {
  for (const auto& k : kernels) {
    Meter warm(false);
    k.run(warm, 1);
    CALLGRIND_ZERO_STATS;
    Meter meter(true);
    k.run(meter, k.callgrind_iterations);
    const std::string label = k.name + " x" + std::to_string(k.callgrind_iterations);
    CALLGRIND_DUMP_STATS_AT(label.c_str());
    std::cout << "counted " << label << '\n';
  }
}

struct Options {
  int pairs = 201;
  double batch_s = 0.01;
  double warmup_s = 0.3;
  std::string filter = ".*";
  std::string json;
  bool callgrind = false;
  bool list = false;
  bool serve = false;
};

inline constexpr const char* kHarnessHelp =
    "Times each kernel against the reference kernel in pairs and prints the median of the\n"
    "per-pair ratios with its spread (docs/PERFORMANCE.md).";

/// The harness's options on `app` (`o` holds the program's defaults); batch_ms and warmup_ms
/// receive --batch-ms and --warmup-ms.
inline void add_options(CLI::App& app, Options& o, double& batch_ms, double& warmup_ms) {
  couav::cli::add_number_option(app, "--pairs", o.pairs, 1, std::numeric_limits<int>::max(),
                                "pairs per kernel (default " + std::to_string(o.pairs) + ")");
  app.add_option("--batch-ms", batch_ms, "length of one batch of a pair (default 10)")
      ->type_name("MS");
  app.add_option("--warmup-ms", warmup_ms, "each kernel's warm-up (default 300)")->type_name("MS");
  app.add_option("--filter", o.filter, "only the kernels whose name matches")->type_name("REGEX");
  app.add_option("--json", o.json, "also write the ratios to FILE")->type_name("FILE");
  app.add_flag("--callgrind", o.callgrind,
               "count instructions instead (run it under valgrind;\n"
               "bench/callgrind_gate.py does)");
  app.add_flag("--list", o.list, "print the kernels' names and exit");
  app.add_flag("--serve", o.serve,
               "read lines 'KERNEL N' on stdin and answer each with the measured\n"
               "seconds of N iterations, so that another program\n"
               "(bench/rl_vs_pytorch.py) can pair its own run with this one's");
}

/// Parses argv into `o`: false when the program should end with `status` (0 after --help, 2
/// after a usage error).
inline bool parse(int argc, char** argv, Options& o, int& status) {
  CLI::App app(kHarnessHelp, std::filesystem::path(argv[0]).filename().string());
  couav::cli::use_conventions(app);
  double batch_ms = o.batch_s * 1e3;
  double warmup_ms = o.warmup_s * 1e3;
  add_options(app, o, batch_ms, warmup_ms);
  const std::vector<std::string_view> args(argv + 1, argv + argc);
  if (const auto exit = couav::cli::parse_or_exit(app, args, std::cout, std::cerr)) {
    status = *exit;
    return false;
  }
  o.batch_s = batch_ms / 1e3;
  o.warmup_s = warmup_ms / 1e3;
  return true;
}

inline void print_table(const std::vector<PairStats>& rows, const std::vector<Kernel>& kernels,
                        int pairs) {
  std::printf("%-28s %12s %12s %9s %17s %9s\n", "kernel", "time us", "ref us", "ratio", "ratio IQR",
              "spread");
  for (const auto& r : rows) {
    std::printf("%-28s %12.3f %12.3f %9.4f %8.4f-%-8.4f %8.1f%%\n", r.name.c_str(), r.workload_us,
                r.reference_us, r.ratio, r.ratio_q1, r.ratio_q3,
                100.0 * (r.ratio_q3 - r.ratio_q1) / r.ratio);
  }
  std::printf("(%d pairs per kernel; time and ref: medians per iteration; spread: IQR / median)\n",
              pairs);
  for (const auto& k : kernels) std::printf("  %-26s %s\n", k.name.c_str(), k.what.c_str());
}

inline void write_json(const std::string& path, const std::vector<PairStats>& rows) {
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "w");
  if (f == nullptr) throw std::runtime_error("cannot write " + tmp);
  std::fprintf(f, "{\n");
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    std::fprintf(f,
                 "  \"%s\": {\"time_us\": %.6g, \"reference_us\": %.6g, \"ratio\": %.6g, "
                 "\"ratio_q1\": %.6g, \"ratio_q3\": %.6g, \"ratio_min\": %.6g, "
                 "\"ratio_max\": %.6g}%s\n",
                 r.name.c_str(), r.workload_us, r.reference_us, r.ratio, r.ratio_q1, r.ratio_q3,
                 r.ratio_min, r.ratio_max, i + 1 < rows.size() ? "," : "");
  }
  std::fprintf(f, "}\n");
  const bool ok = std::fclose(f) == 0;
  if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot write " + path);
  }
}

/// Answers 'KERNEL N' lines with the measured seconds of N iterations ('ERROR ...' otherwise).
inline void serve(const std::vector<Kernel>& kernels) {
  std::map<std::string, const Kernel*> by_name;
  for (const auto& k : kernels) by_name[k.name] = &k;
  std::string name;
  long n = 0;
  while (std::cin >> name >> n) {
    const auto it = by_name.find(name);
    if (it == by_name.end() || n < 1 || n > (1L << 24)) {
      std::cout << "ERROR unknown kernel or count: " << name << ' ' << n << std::endl;
      continue;
    }
    Meter meter(false);
    it->second->run(meter, static_cast<int>(n));
    std::cout << meter.seconds() << std::endl;
  }
}

/// The whole program: `kernels` are the workloads (the reference kernel is added here).
/// `default_pairs`: enough that a run lasts well beyond the machine's slow spells (tens of
/// seconds), so that they touch a minority of every kernel's pairs.
inline int main(int argc, char** argv, std::vector<Kernel> kernels, int default_pairs = 201) {
  Options o;
  o.pairs = default_pairs;
  int status = 0;
  if (!parse(argc, argv, o, status)) return status;
  const Kernel reference = reference_kernel();
  const std::regex filter(o.filter);
  std::vector<Kernel> selected;
  for (auto& k : kernels) {
    if (std::regex_search(k.name, filter)) selected.push_back(std::move(k));
  }
  if (o.list) {
    for (const auto& k : selected) std::cout << k.name << '\n';
    return 0;
  }
  if (o.serve) {
    selected.push_back(reference);
    for (const auto& k : selected) warm_up(k, o.warmup_s);
    serve(selected);
    return 0;
  }
  if (o.callgrind) {
    selected.insert(selected.begin(), reference);
    count_instructions(selected);
    return 0;
  }
  const auto rows = interleave(reference, selected, o.pairs, o.batch_s, o.warmup_s);
  print_table(rows, selected, o.pairs);
  if (!o.json.empty()) write_json(o.json, rows);
  return 0;
}

}  // namespace couav::bench
