#include "couav/methods/methods.hpp"

#include <algorithm>
#include <cctype>
#include <stdexcept>

#include "couav/planners/alns.hpp"
#include "couav/planners/baselines.hpp"
#include "couav/planners/genetic.hpp"

namespace couav::methods {
namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

}  // namespace

const std::vector<MethodInfo>& all_methods() {
  using world::InformationMode;
  static const std::vector<MethodInfo> methods = {
      {.name = "couav-pro",
       .label = "CoUAV-Pro",
       .learns = true,
       .distributed = true,
       .in_paper = true,
       .information = InformationMode::kShared},
      {.name = "sac", .label = "SAC", .learns = true, .in_paper = true},
      {.name = "masac",
       .label = "MASAC",
       .learns = true,
       .distributed = true,
       .in_paper = true,
       .information = InformationMode::kOwn},
      {.name = "dqn", .label = "DQN", .learns = true, .in_paper = true},
      {.name = "ga", .label = "GA", .in_paper = true},
      {.name = "rnd", .label = "RND", .in_paper = true},
      {.name = "greedy", .label = "Greedy"},
      {.name = "alns", .label = "ALNS"},
      {.name = "alns-reward", .label = "ALNS (reward)"},
  };
  return methods;
}

std::string methods_csv() {
  std::string csv = "name,label,learns,distributed,in_paper\n";
  for (const MethodInfo& m : all_methods()) {
    csv += m.name + "," + m.label + "," + (m.learns ? "1" : "0") + "," +
           (m.distributed ? "1" : "0") + "," + (m.in_paper ? "1" : "0") + "\n";
  }
  return csv;
}

const MethodInfo& method_info(std::string_view name) {
  std::string key = lower(name);
  std::replace(key.begin(), key.end(), '_', '-');  // the wire's couav_pro, alns_reward
  if (key == "random") key = "rnd";
  if (key == "heuristic") key = "alns";
  if (key == "couavpro") key = "couav-pro";
  for (const MethodInfo& m : all_methods()) {
    if (m.name == key) return m;
  }
  std::string valid;
  for (const MethodInfo& m : all_methods()) valid += (valid.empty() ? "" : ", ") + m.name;
  throw std::invalid_argument("unknown method '" + std::string(name) + "' (valid: " + valid + ")");
}

std::unique_ptr<world::Policy> make_policy(std::string_view name, const config::Config& cfg,
                                           std::uint64_t seed, int station) {
  const MethodInfo& info = method_info(name);
  if (station >= 0 && !info.distributed) {
    throw std::invalid_argument("method " + info.name +
                                " is centralised: it runs as the central agent, not per station");
  }
  if (info.learns) {
    return std::make_unique<agents::Learner>(agents::parse_method(info.name), cfg, seed, station);
  }
  if (info.name == "ga") return std::make_unique<planners::GeneticPolicy>();
  if (info.name == "alns") return std::make_unique<planners::AlnsPolicy>();
  if (info.name == "alns-reward") {
    return std::make_unique<planners::AlnsPolicy>(planners::AlnsGoal::kReward);
  }
  if (info.name == "greedy") return std::make_unique<planners::GreedyPolicy>();
  return std::make_unique<planners::RandomPolicy>();
}

agents::Learner* as_learner(world::Policy& policy) {
  return dynamic_cast<agents::Learner*>(&policy);
}

}  // namespace couav::methods
