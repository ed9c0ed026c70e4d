// Writes the generated part of the fuzz targets' seed corpora (fuzz/corpus/<target>/): the
// samples of a short run of the small configuration as the services write them, so that the
// fuzzers start from inputs every check accepts and reach the cores. The hand-written seeds
// (requests, YAML, impairment lines) are committed as they are. Run by `scripts/fuzz.sh
// --write-seeds`; the output is deterministic (same files for the same code).
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <string>
#include <vector>

#include "checkpoint_support.hpp"
#include "couav/fleet_sim/fleet_sim.hpp"
#include "couav/fleet_sim/messages.hpp"
#include "couav/msg/couavPubSubTypes.h"
#include "fuzz_support.hpp"

namespace {

namespace fs = couav::fleet_sim;
namespace msg = couav::msg;
using couav::fuzz::encode;
using couav::fuzz::join_chunks;

void write(const std::filesystem::path& dir, const std::string& name, const std::string& bytes) {
  std::filesystem::create_directories(dir);
  std::ofstream(dir / name, std::ios::binary | std::ios::trunc) << bytes;
}

std::string tagged(char tag, const std::string& bytes) { return std::string(1, tag) + bytes; }

// Each deciding UAV of `station` takes its first feasible task that no UAV took this step.
std::vector<couav::world::Action> first_feasible(const fs::FleetSim& sim, int station,
                                                 std::set<int>& taken) {
  return couav::fuzz::first_feasible(*sim.view(station).observation, sim.world().return_action(),
                                     taken);
}

// Every participant takes its UAVs' first feasible tasks; the world advances. False once the
// round is over.
bool play_step(fs::FleetSim& sim) {
  if (sim.episode_done()) return false;
  std::set<int> taken;
  for (int p : sim.participants()) {
    std::vector<couav::world::Action> actions;
    for (int g = 0; g < sim.world().config().world.num_stations; ++g) {
      if (p != fs::kCentral && p != g) continue;
      for (const auto& a : first_feasible(sim, g, taken)) actions.push_back(a);
    }
    sim.submit(p, actions);
  }
  (void)sim.advance();
  return !sim.episode_done();
}

fs::FleetSim started_run(const std::string& method) {
  fs::RunSpec spec;
  spec.run_id = "fuzz";
  spec.method = method;
  spec.train_episodes = 1;
  spec.eval_episodes = 1;
  fs::FleetSim sim(couav::fuzz::small_config(), spec);
  sim.begin_episode();
  return sim;
}

void station_seeds(const std::filesystem::path& corpus) {
  fs::FleetSim distributed = started_run("masac");
  fs::FleetSim central = started_run("greedy");
  std::vector<std::string> chunks;
  for (int step = 0; step < 4; ++step) {
    chunks.push_back(
        tagged(0, encode<msg::ObservationPubSubType>(fs::observation_msg(distributed, 0))));
    chunks.push_back(
        tagged(1, encode<msg::GlobalObservationPubSubType>(fs::global_observation_msg(central))));
    if (!play_step(distributed) || !play_step(central)) break;
  }
  write(corpus / "station_samples", "four-steps", join_chunks(chunks));
}

void world_state_seeds(const std::filesystem::path& corpus) {
  fs::FleetSim sim = started_run("greedy");
  write(corpus / "world_state", "start", sim.global_state());
  for (int step = 0; step < 12 && play_step(sim); ++step) {
  }
  write(corpus / "world_state", "step-12", sim.global_state());
}

void fleet_seeds(const std::filesystem::path& corpus) {
  fs::FleetSim sim = started_run("masac");
  std::vector<std::string> chunks;
  for (int step = 0; step < 12; ++step) {
    std::set<int> taken;
    for (int station : sim.participants()) {
      msg::Actions a;
      fs::stamp(a, sim);
      a.station(station);
      for (const auto& action : first_feasible(sim, station, taken)) {
        msg::Action x;
        x.uav(action.uav);
        x.choice(action.choice);
        a.actions().push_back(x);
      }
      a.compute_us(10.0);
      chunks.push_back(tagged(0, encode<msg::ActionsPubSubType>(a)));
    }
    msg::LinkResponse r;
    fs::stamp(r, sim);
    for (const auto& news : sim.uplinks()) {
      msg::Delivery d;
      d.to_station((news.from_station + 1) % 4);
      d.delivery_step(sim.step());
      d.news(fs::to_msg(news));
      r.deliveries().push_back(d);
    }
    r.messages(static_cast<std::uint32_t>(r.deliveries().size()));
    chunks.push_back(tagged(1, encode<msg::LinkResponsePubSubType>(r)));
    chunks.push_back(std::string(1, 2));
    if (!play_step(sim)) break;
  }
  write(corpus / "fleet_samples", "twelve-steps", join_chunks(chunks));
}

void link_request_seeds(const std::filesystem::path& corpus) {
  fs::FleetSim sim = started_run("masac");
  std::vector<std::string> chunks;
  for (int step = 0; step < 25; ++step) {
    msg::LinkRequest request;
    fs::stamp(request, sim);
    for (const auto& news : sim.uplinks()) request.uplinks().push_back(fs::to_msg(news));
    chunks.push_back(encode<msg::LinkRequestPubSubType>(request));
    if (!play_step(sim)) break;
  }
  write(corpus / "link_request", "twenty-five-steps", join_chunks(chunks));
}

void metrics_seeds(const std::filesystem::path& corpus) {
  fs::FleetSim sim = started_run("greedy");
  while (play_step(sim)) {
  }
  std::vector<std::string> chunks;
  chunks.push_back(tagged(0, encode<msg::EpisodeMetricsPubSubType>(
                                 fs::episode_metrics_msg(sim, couav::fuzz::small_config()))));
  msg::TrainingMetrics t;
  t.run_id("fuzz");
  t.method("masac");
  t.station(2);
  t.episode(0);
  t.updates(12);
  msg::Metric alpha;
  alpha.name("alpha");
  alpha.value(0.2);
  t.metrics().push_back(alpha);
  chunks.push_back(tagged(1, encode<msg::TrainingMetricsPubSubType>(t)));
  msg::LinkMetrics l;
  l.run_id("fuzz");
  l.episode(0);
  l.phase(0);
  l.step(10);
  for (const char* name :
       {"uplink_messages", "uplink_bytes", "downlink_messages", "downlink_bytes", "latency_s"}) {
    msg::Metric m;
    m.name(name);
    m.value(3.0);
    l.metrics().push_back(m);
  }
  chunks.push_back(tagged(2, encode<msg::LinkMetricsPubSubType>(l)));
  msg::RunEvent e;
  e.run_id("fuzz");
  e.source("satellite_link");
  e.ordinal(0);
  e.phase(1);
  e.episode(0);
  e.step(10);
  e.kind("impairment");
  e.detail("uplink_latency_s 0.0 -> 0.6");
  msg::ConfigEntry fact;
  fact.key("by");
  fact.value("ctl");
  e.facts().push_back(fact);
  chunks.push_back(tagged(static_cast<char>(0xF0), encode<msg::RunEventPubSubType>(e)));
  write(corpus / "metrics_samples", "one-of-each", join_chunks(chunks));
}

}  // namespace

// Each checkpoint learner's own checkpoint, as a file and as the payload inside its seal (the
// sealed header is 16 bytes, the checksum 8).
void checkpoint_seeds(const std::filesystem::path& corpus) {
  const char* names[3] = {"sac", "dqn", "couav-pro"};
  for (std::uint8_t m = 0; m < 3; ++m) {
    const std::string file = couav::fuzz::checkpoint_learner(m).checkpoint();
    write(corpus / "checkpoint", std::string(names[m]) + "-file",
          tagged(static_cast<char>(m), file));
    write(corpus / "checkpoint", std::string(names[m]) + "-payload",
          tagged(static_cast<char>(m | 4U), file.substr(16, file.size() - 24)));
  }
}

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: write_seeds CORPUS_DIR\n";
    return 2;
  }
  const std::filesystem::path corpus = argv[1];
  station_seeds(corpus);
  world_state_seeds(corpus);
  fleet_seeds(corpus);
  link_request_seeds(corpus);
  metrics_seeds(corpus);
  checkpoint_seeds(corpus);
  return 0;
}
