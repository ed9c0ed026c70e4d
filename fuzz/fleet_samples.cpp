// Actions and link responses as fleet_sim takes them: each chunk of the input
// (fuzz_support.hpp) is one sample, its first byte choosing what it is (0: a station's Actions,
// 1: the link's LinkResponse, 2: the end of the step, whoever has not answered missed it), the
// rest its CDR bytes. Each is decoded as the reader decodes it and checked as the node checks
// it (sample_checks.hpp) before the simulator core takes it; a refusal is a problem string or
// std::invalid_argument, and the run goes on. A step runs in the node's order: the link's
// exchange (the first response it accepts; none is an idle link), then the actions, then the
// advance. A new run for every input.
#include <cstddef>
#include <cstdint>
#include <stdexcept>

#include "couav/fleet_sim/fleet_sim.hpp"
#include "couav/fleet_sim/sample_checks.hpp"
#include "couav/msg/couavPubSubTypes.h"
#include "fuzz_support.hpp"

namespace fs = couav::fleet_sim;

namespace {

struct Step {
  bool delivered = false;  // the link's exchange of this step is over
};

// The link's exchange ends with no delivery (as for an idle link) if it has not ended yet.
void end_exchange(fs::FleetSim& sim, Step& step) {
  if (step.delivered) return;
  sim.deliver({}, 0, 0.0, 0.0, 0);
  step.delivered = true;
}

void take_actions(fs::FleetSim& sim, const couav::msg::Actions& a) {
  if (fs::arrival_of("actions", a, sim, "").kind != fs::Arrival::Kind::kCurrent) return;
  if (!fs::compute_problem(a.compute_us()).empty() || !a.failure().empty()) return;
  try {
    sim.submit(a.station(), fs::actions_of(a));
  } catch (const std::invalid_argument&) {
    // refused, naming the UAV and choice
  }
}

void take_response(fs::FleetSim& sim, const couav::msg::LinkResponse& r, Step& step) {
  if (step.delivered) return;  // the node reads responses only during the exchange
  if (fs::arrival_of("link_response", r, sim, "").kind != fs::Arrival::Kind::kCurrent) return;
  const fs::CheckedResponse checked = fs::check_link_response(r, sim.step());
  if (!checked.problem.empty()) return;
  try {
    sim.deliver(checked.deliveries, checked.messages, checked.bytes, checked.cost, checked.lost);
    step.delivered = true;
  } catch (const std::invalid_argument&) {
    // a delivery that does not fit the round: World::receive_news changed nothing
  }
}

void end_step(fs::FleetSim& sim, Step& step) {
  end_exchange(sim, step);
  step = {};
  for (int p : sim.participants()) {
    if (!sim.has_submitted(p)) sim.miss(p);
  }
  (void)sim.advance();
  if (sim.episode_done() && !sim.finished()) sim.begin_episode();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const couav::config::Config cfg = couav::fuzz::small_config();
  fs::RunSpec spec;
  spec.run_id = "fuzz";
  spec.method = "masac";
  spec.seed = 1;
  spec.train_episodes = 1;
  spec.eval_episodes = 1;
  fs::FleetSim sim(cfg, spec);
  sim.begin_episode();
  Step step;
  couav::fuzz::for_each_chunk(data, size, [&](const std::uint8_t* chunk, std::size_t length) {
    if (length == 0 || sim.finished()) return;
    if (chunk[0] == 0) {
      couav::msg::Actions a;
      if (couav::fuzz::decode<couav::msg::ActionsPubSubType>(chunk + 1, length - 1, a)) {
        end_exchange(sim, step);
        take_actions(sim, a);
      }
    } else if (chunk[0] == 1) {
      couav::msg::LinkResponse r;
      if (couav::fuzz::decode<couav::msg::LinkResponsePubSubType>(chunk + 1, length - 1, r)) {
        take_response(sim, r, step);
      }
    } else if (!sim.episode_done()) {
      end_step(sim, step);
    }
  });
  return 0;
}
