#include "couav/fleet_sim/participant_checks.hpp"

#include <array>
#include <string_view>
#include <vector>

#include "couav/config/loader.hpp"
#include "couav/service/managed_node.hpp"
#include "couav/util/files.hpp"
#include "couav/util/wire.hpp"

namespace couav::fleet_sim {
namespace {

constexpr std::array<std::string_view, 4> kRoles = {"fleet_sim", "station_agent", "satellite_link",
                                                    "metrics_collector"};
// The longest value a key takes as YAML (a per-type list is a few dozen bytes); the type's
// maximum size counts 255 bytes for a string.
constexpr std::size_t kMaxValueBytes = 254;

std::string state_name(std::uint8_t state) {
  switch (state) {
    case msg::lifecycle::kUnconfigured: return "unconfigured";
    case msg::lifecycle::kInactive: return "inactive";
    case msg::lifecycle::kActive: return "active";
    case msg::lifecycle::kFinalized: return "finalized";
    default: return "in state " + std::to_string(state);
  }
}

}  // namespace

std::string participant_info_problem(const msg::ParticipantInfo& info) {
  if (auto p = util::run_id_problem(info.participant(), "participant_info.participant");
      !p.empty()) {
    return p;
  }
  bool known = false;
  for (const auto role : kRoles) known = known || info.role() == role;
  if (!known) return "participant_info.role: '" + info.role().substr(0, 64) + "' is no service";
  if (info.state() < msg::lifecycle::kUnconfigured || info.state() > msg::lifecycle::kFinalized) {
    return "participant_info.state: " + std::to_string(info.state()) + " is no lifecycle state";
  }
  if (!info.method().empty()) {
    if (auto p = util::name_problem(info.method(), "participant_info.method"); !p.empty()) return p;
  }
  const bool configured =
      info.state() == msg::lifecycle::kInactive || info.state() == msg::lifecycle::kActive;
  if (configured && info.config().empty()) {
    return "participant_info.config: empty for a participant that is " + state_name(info.state());
  }
  for (std::size_t i = 0; i < info.config().size(); ++i) {
    const auto& entry = info.config()[i];
    const std::string field = "participant_info.config[" + std::to_string(i) + "]";
    if (auto p = util::name_problem(entry.key(), field + ".key"); !p.empty()) return p;
    if (entry.value().size() > kMaxValueBytes) {
      return field + ".value: " + std::to_string(entry.value().size()) + " bytes, at most " +
             std::to_string(kMaxValueBytes);
    }
  }
  return {};
}

std::string disagreement(const msg::ParticipantInfo& info, const std::string& method,
                         const config::Config& run_cfg) {
  const std::string& who = info.participant();
  if (info.role() == "station_agent" && info.method() != method) {
    return who + " runs method '" + info.method() + "', the run's is '" + method +
           "' (start it with --method " + method + ")";
  }
  if (info.state() != msg::lifecycle::kActive) return who + " is " + state_name(info.state());
  if (info.config_fingerprint() == util::fnv1a64(config::dump_yaml(run_cfg))) return {};
  const std::vector<config::KeyInfo> mine = config::describe_keys(run_cfg);
  const auto& theirs = info.config();
  // The first key that differs in name or value, in schema order (the message after the loop).
  std::size_t i = 0;
  std::string value;  // fleet_sim's, as an announcement carries it
  for (; i < mine.size() && i < theirs.size(); ++i) {
    if (theirs[i].key() != mine[i].key) break;
    value = service::announced_value(mine[i].value);
    if (theirs[i].value() != value) break;
  }
  if (i < mine.size() && i < theirs.size()) {
    if (theirs[i].key() != mine[i].key) {
      return who + "'s configuration has key " + theirs[i].key() + " where fleet_sim's has " +
             mine[i].key + " (another couav version?)";
    }
    if (mine[i].key == "seed") {
      return who + " is configured with seed " + theirs[i].value() + ", the run's seed is " +
             mine[i].value + " (configure every service with --set seed=" + mine[i].value +
             ", or start with seed 0: the configured one)";
    }
    return who + "'s configuration differs from fleet_sim's at " + mine[i].key + ": " +
           theirs[i].value() + " (fleet_sim: " + value + ")";
  }
  if (theirs.size() != mine.size()) {
    return who + "'s configuration has " + std::to_string(theirs.size()) + " keys, fleet_sim's " +
           std::to_string(mine.size()) + " (another couav version?)";
  }
  return who +
         "'s configuration fingerprint differs from fleet_sim's though every key is equal "
         "(another couav version?)";
}

}  // namespace couav::fleet_sim
