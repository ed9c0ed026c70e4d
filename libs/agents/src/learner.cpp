#include "couav/agents/learner.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <variant>

#include "couav/agents/encoder.hpp"
#include "couav/rl/agents.hpp"
#include "couav/util/files.hpp"
#include "couav/util/wire.hpp"

namespace couav::agents {

std::string method_name(Method method) {
  switch (method) {
    case Method::kCoUavPro: return "CoUAV-Pro";
    case Method::kMasac: return "MASAC";
    case Method::kSac: return "SAC";
    case Method::kDqn: return "DQN";
  }
  return "unknown";
}

Method parse_method(std::string_view name) {
  std::string lower;
  for (char c : name) {
    lower.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
  }
  if (lower == "couav-pro" || lower == "couavpro") return Method::kCoUavPro;
  if (lower == "masac") return Method::kMasac;
  if (lower == "sac") return Method::kSac;
  if (lower == "dqn") return Method::kDqn;
  throw std::invalid_argument("unknown learning method '" + std::string(name) +
                              "' (couav-pro, masac, sac, dqn)");
}

world::InformationMode information_of(Method method) {
  switch (method) {
    case Method::kCoUavPro: return world::InformationMode::kShared;
    case Method::kMasac: return world::InformationMode::kOwn;
    case Method::kSac:
    case Method::kDqn: return world::InformationMode::kGlobal;
  }
  return world::InformationMode::kGlobal;
}

namespace {

// 3: tensors as the project's own records (libs/rl tensor_archive.hpp), no longer libtorch's
// archive; a file of format 2 is refused by its magic.
constexpr std::string_view kCheckpointMagic = "CUAVCKP3";
// A round start (Learner::round_start) whose buffers are fill levels of this learner's own.
constexpr std::string_view kRoundStartMagic = "CUAVRND1";

bool distributed(Method m) { return m == Method::kCoUavPro || m == Method::kMasac; }

// A decision waiting for its outcome: completed at the UAV's next decision or at round end.
struct Pending {
  bool active = false;
  int agent = 0;
  std::vector<float> obs, extra;
  std::vector<std::uint8_t> mask;
  int action = 0;
  double reward = 0.0;
};

void write_blob(std::ostream& out, const std::string& blob) {
  const std::uint64_t size = blob.size();
  out.write(reinterpret_cast<const char*>(&size), sizeof size);
  out.write(blob.data(), static_cast<std::streamsize>(blob.size()));
}

std::string read_blob(std::istream& in) {
  std::uint64_t size = 0;
  in.read(reinterpret_cast<char*>(&size), sizeof size);
  // A section is never longer than what is left of the checkpoint: checked before the size
  // from the file is allocated (a forged size of gigabytes, found by the checkpoint fuzzer).
  const std::streamsize left = in ? in.rdbuf()->in_avail() : 0;
  if (!in || left < 0 || size > static_cast<std::uint64_t>(left)) {
    throw std::runtime_error("truncated section");
  }
  std::string blob(size, '\0');
  in.read(blob.data(), static_cast<std::streamsize>(size));
  if (!in) throw std::runtime_error("truncated section");
  return blob;
}

}  // namespace

struct Learner::Impl {
  Method method;
  config::Config cfg;
  DecisionEncoder encoder;
  int extra_dim = 0;
  std::vector<rl::DiscreteSac> sac;  // one per station (distributed) or one central
  std::vector<rl::Dqn> dqn;          // one central (DQN)
  std::vector<rl::ReplayBuffer> buffers;
  // One RNG per agent, seeded by its station: a learner of all stations draws exactly what
  // four single-station learners (one per station agent process) draw.
  std::vector<util::Rng> rngs;
  int only_station = -1;  // >= 0: this learner serves one station (a station agent service)
  bool training = true;
  LearnerStats stats;
  std::vector<Pending> pending;
  rl::Batch batch;
  int last_model_sync_step = -1;
  // Scratch for one decision.
  std::vector<float> features, extra;
  std::vector<std::uint8_t> mask;
  std::vector<int> slots;

  Impl(Method m, const config::Config& c, std::uint64_t seed, int station)
      : method(m),
        cfg(c),
        encoder(c, c.rl.candidates,
                distributed(m) ? FleetView::kOwnStation : FleetView::kWholeFleet),
        only_station(station) {
    rl::configure_torch(cfg.rl.threads);
    if (station >= 0) {
      if (!distributed(method)) {
        throw std::invalid_argument(method_name(method) +
                                    " is centralised: it cannot serve a single station");
      }
      if (station >= c.world.num_stations) {
        throw std::invalid_argument("station " + std::to_string(station) + " out of range [0, " +
                                    std::to_string(c.world.num_stations) + ")");
      }
      if (c.sharing.model_sync_every > 0) {
        throw std::invalid_argument(
            "sharing.model_sync_every > 0 (parameter averaging) needs all stations' networks in "
            "one learner; a single-station learner (the station_agent service) supports only 0");
      }
    }
    // CoUAV-Pro's critic-only input: what the station heard of the other stations' UAVs.
    extra_dim = method == Method::kCoUavPro && c.sharing.critic_extras != 0
                    ? encoder.critic_extra_dim()
                    : 0;
    const int agents = station >= 0 ? 1 : distributed(method) ? c.world.num_stations : 1;
    for (int a = 0; a < agents; ++a) {
      const auto agent_station = static_cast<unsigned>(station >= 0 ? station : a);
      const std::uint64_t agent_seed = util::stream_seed(seed, 100U + agent_station);
      rngs.emplace_back(seed, 0x4C524EU + agent_station);
      if (method == Method::kDqn) {
        dqn.emplace_back(encoder.obs_dim(), encoder.num_actions(), c.rl, agent_seed, kSlotFeatures);
      } else {
        sac.emplace_back(encoder.obs_dim(), extra_dim, encoder.num_actions(), c.rl, agent_seed,
                         kSlotFeatures, extra_dim > 0 ? kSlotExtras : 0);
      }
      buffers.emplace_back(static_cast<std::size_t>(c.rl.replay_capacity), encoder.obs_dim(),
                           extra_dim, encoder.num_actions());
    }
    features.resize(static_cast<std::size_t>(encoder.obs_dim()));
    extra.resize(static_cast<std::size_t>(extra_dim));
    mask.resize(static_cast<std::size_t>(encoder.num_actions()));
    slots.resize(static_cast<std::size_t>(encoder.candidates()));
  }

  [[nodiscard]] int agent_of(int station) const {
    return distributed(method) && only_station < 0 ? station : 0;
  }
  [[nodiscard]] bool serves(int station) const {
    return only_station < 0 || station == only_station;
  }

  [[nodiscard]] bool is_sync_step(int step) const {
    return method == Method::kCoUavPro && step > 0 && step % cfg.sharing.sync_interval_steps == 0;
  }

  void fill_extra(const world::Scenario& scenario, const world::StationObservation& obs,
                  std::size_t index) {
    if (extra_dim > 0) encoder.encode_critic_extra(scenario, obs, index, slots, extra);
  }

  int choose(int agent) {
    ++stats.decisions;
    if (method == Method::kDqn) {
      const auto& r = cfg.rl;
      const double progress =
          std::min(1.0, static_cast<double>(stats.decisions) / r.dqn_epsilon_decay_decisions);
      const double epsilon =
          training ? r.dqn_epsilon_start + (r.dqn_epsilon_end - r.dqn_epsilon_start) * progress
                   : 0.0;
      return dqn[0].act(features, mask, rngs[0], epsilon);
    }
    return sac[static_cast<std::size_t>(agent)].act(
        features, mask, rngs[static_cast<std::size_t>(agent)], training);
  }

  void learn(int agent) {
    auto& buffer = buffers[static_cast<std::size_t>(agent)];
    if (buffer.size() < static_cast<std::size_t>(std::max(cfg.rl.warmup_transitions, 1))) return;
    for (int u = 0; u < cfg.rl.updates_per_decision; ++u) {
      buffer.sample(cfg.rl.batch_size, rngs[static_cast<std::size_t>(agent)], batch);
      if (method == Method::kDqn) {
        stats.critic_loss_sum += dqn[0].update(batch).loss;
      } else {
        stats.critic_loss_sum += sac[static_cast<std::size_t>(agent)].update(batch).critic_loss;
      }
      ++stats.updates;
    }
  }

  void store(Pending& p, std::span<const float> next_obs, std::span<const float> next_extra,
             std::span<const std::uint8_t> next_mask, bool done) {
    buffers[static_cast<std::size_t>(p.agent)].add({p.obs, p.extra, p.mask, p.action,
                                                    static_cast<float>(p.reward), next_obs,
                                                    next_extra, next_mask, done});
    ++stats.transitions;
    p.active = false;
    learn(p.agent);
  }

  // Parameter averaging over the satellite every model_sync_every syncs (CoUAV-Pro option).
  void maybe_sync_models(int step) {
    if (method != Method::kCoUavPro || cfg.sharing.model_sync_every <= 0 || !training) return;
    if (!is_sync_step(step) || step == last_model_sync_step) return;
    last_model_sync_step = step;
    const int sync_index = step / cfg.sharing.sync_interval_steps;
    if (sync_index % cfg.sharing.model_sync_every != 0) return;
    std::vector<float> mean = sac[0].flat_parameters();
    for (std::size_t a = 1; a < sac.size(); ++a) {
      const auto p = sac[a].flat_parameters();
      for (std::size_t i = 0; i < mean.size(); ++i) mean[i] += p[i];
    }
    for (float& v : mean) v /= static_cast<float>(sac.size());
    for (auto& agent : sac) agent.set_flat_parameters(mean);
    ++stats.model_syncs;
    stats.model_sync_bytes +=
        2.0 * static_cast<double>(sac.size()) * static_cast<double>(mean.size() * sizeof(float));
  }

  void act(const world::Scenario& scenario, const world::CostModel& costs,
           std::span<const world::StationObservation> observations,
           std::vector<world::Action>& actions) {
    if (!observations.empty()) maybe_sync_models(observations.front().step);
    world::StepClaims claims(scenario.num_tasks(), cfg.world.num_stations, information_of(method));
    const int return_choice = scenario.num_tasks();
    for (const auto& obs : observations) {
      if (!serves(obs.station)) continue;
      const int agent = agent_of(obs.station);
      for (std::size_t i = 0; i < obs.deciding_uavs.size(); ++i) {
        const int uav = obs.deciding_uavs[i];
        encoder.encode(scenario, costs, obs, i, claims, features, mask, slots);
        fill_extra(scenario, obs, i);
        Pending& p = pending[static_cast<std::size_t>(uav)];
        if (p.active && training) store(p, features, extra, mask, false);
        const int action = choose(agent);
        const int slot_task =
            action == encoder.return_action() ? -1 : slots[static_cast<std::size_t>(action)];
        const int choice = slot_task < 0 ? return_choice : slot_task;
        if (slot_task >= 0) claims.claim(slot_task, obs.station);
        actions.push_back({uav, choice});
        p = Pending{true, agent, features, extra, mask, action, 0.0};
      }
    }
  }

  void after_step(const world::StepResult& result) {
    for (std::size_t u = 0; u < pending.size(); ++u) {
      if (pending[u].active) pending[u].reward += result.uav_rewards[u];
    }
    if (!result.done) return;
    if (training) ++stats.episodes;
    std::fill(features.begin(), features.end(), 0.0F);
    std::fill(extra.begin(), extra.end(), 0.0F);
    std::fill(mask.begin(), mask.end(), 0);
    mask.back() = 1;
    for (auto& p : pending) {
      if (p.active && training) store(p, features, extra, mask, true);
      p.active = false;
    }
  }

  // Whether every buffer has room for a whole round (every UAV deciding at every step).
  [[nodiscard]] bool rounds_fit() const {
    const auto round =
        static_cast<std::size_t>(cfg.world.max_steps) *
        static_cast<std::size_t>(cfg.world.num_stations * cfg.world.uavs_per_station);
    return std::all_of(buffers.begin(), buffers.end(),
                       [&](const rl::ReplayBuffer& b) { return b.capacity() - b.size() > round; });
  }

  // `fill_only`: the buffers' fill levels in place of their rows (a round start).
  [[nodiscard]] std::string checkpoint(bool fill_only = false) const {
    if (std::any_of(pending.begin(), pending.end(), [](const Pending& p) { return p.active; })) {
      throw std::logic_error("Learner::checkpoint: only between rounds");
    }
    std::ostringstream out(std::ios::binary);
    const std::uint64_t header[5] = {static_cast<std::uint64_t>(method), sac.size() + dqn.size(),
                                     static_cast<std::uint64_t>(encoder.obs_dim()),
                                     static_cast<std::uint64_t>(extra_dim),
                                     static_cast<std::uint64_t>(only_station + 1)};
    out.write(reinterpret_cast<const char*>(header), sizeof header);
    for (std::size_t a = 0; a < buffers.size(); ++a) {
      std::ostringstream net(std::ios::binary);
      if (method == Method::kDqn) {
        dqn[a].save(net);
      } else {
        sac[a].save(net);
      }
      write_blob(out, net.str());
      std::ostringstream buffer(std::ios::binary);
      if (fill_only) {
        buffer << buffers[a].size();
      } else {
        buffers[a].save(buffer);
      }
      write_blob(out, buffer.str());
    }
    for (const util::Rng& r : rngs) {
      std::ostringstream engine;
      engine << r.engine_state();
      write_blob(out, engine.str());
    }
    const double counters[8] = {static_cast<double>(stats.episodes),
                                static_cast<double>(stats.decisions),
                                static_cast<double>(stats.transitions),
                                static_cast<double>(stats.updates),
                                stats.critic_loss_sum,
                                static_cast<double>(stats.model_syncs),
                                stats.model_sync_bytes,
                                static_cast<double>(last_model_sync_step)};
    out.write(reinterpret_cast<const char*>(counters), sizeof counters);
    return util::seal(fill_only ? kRoundStartMagic : kCheckpointMagic, out.str());
  }

  // `fill_only`: a round start of this learner (its buffers truncated to their fill levels).
  void restore(std::string_view sealed, std::string_view what, bool fill_only = false) {
    const std::string payload =
        util::unseal(fill_only ? kRoundStartMagic : kCheckpointMagic, sealed, what);
    std::istringstream in(payload, std::ios::binary);
    std::uint64_t header[5] = {};
    in.read(reinterpret_cast<char*>(header), sizeof header);
    if (!in || header[0] != static_cast<std::uint64_t>(method) ||
        header[1] != sac.size() + dqn.size() ||
        header[2] != static_cast<std::uint64_t>(encoder.obs_dim()) ||
        header[3] != static_cast<std::uint64_t>(extra_dim) ||
        header[4] != static_cast<std::uint64_t>(only_station + 1)) {
      throw std::runtime_error(std::string(what) + ": checkpoint of another method or shape (" +
                               method_name(method) + " expected)");
    }
    // Load into fresh copies first, so a failure leaves this learner untouched.
    Impl fresh(method, cfg, 0, only_station);
    try {
      for (std::size_t a = 0; a < buffers.size(); ++a) {
        std::istringstream net(read_blob(in), std::ios::binary);
        if (method == Method::kDqn) {
          fresh.dqn[a].load(net);
        } else {
          fresh.sac[a].load(net);
        }
        std::istringstream buffer(read_blob(in), std::ios::binary);
        if (fill_only) {
          std::size_t fill = 0;
          buffer >> fill;
          fresh.buffers[a] = buffers[a];
          fresh.buffers[a].truncate(fill);
        } else {
          fresh.buffers[a].load(buffer);
        }
      }
      for (util::Rng& r : fresh.rngs) {
        std::istringstream engine(read_blob(in));
        r.set_engine_state(engine);
      }
      double counters[8] = {};
      in.read(reinterpret_cast<char*>(counters), sizeof counters);
      if (!in) throw std::runtime_error("truncated counters");
      // Counts checked before they are cast (casting NaN or 1e300 is undefined behaviour).
      auto count = [&](int i) {
        const auto c = util::as_count(counters[i]);
        if (!c) throw std::runtime_error("counter " + std::to_string(i) + " is not a count");
        return *c;
      };
      fresh.stats.episodes = count(0);
      fresh.stats.decisions = count(1);
      fresh.stats.transitions = count(2);
      fresh.stats.updates = count(3);
      if (!std::isfinite(counters[4]) || !std::isfinite(counters[6]) || counters[6] < 0.0) {
        throw std::runtime_error("a loss sum or byte count is not finite");
      }
      fresh.stats.critic_loss_sum = counters[4];
      fresh.stats.model_syncs = count(5);
      fresh.stats.model_sync_bytes = counters[6];
      if (!(counters[7] >= -1.0 && counters[7] <= 1e9)) {
        throw std::runtime_error("the last model sync step is not a step");
      }
      fresh.last_model_sync_step = static_cast<int>(counters[7]);
    } catch (const std::exception& e) {
      throw std::runtime_error(std::string(what) + ": " + e.what());
    }
    sac = std::move(fresh.sac);
    dqn = std::move(fresh.dqn);
    buffers = std::move(fresh.buffers);
    rngs = std::move(fresh.rngs);
    stats = fresh.stats;
    last_model_sync_step = fresh.last_model_sync_step;
  }
};

Learner::Learner(Method method, const config::Config& cfg, std::uint64_t seed, int station)
    : impl_(std::make_unique<Impl>(method, cfg, seed, station)) {}
Learner::~Learner() = default;

std::string Learner::name() const { return method_name(impl_->method); }
world::InformationMode Learner::information() const { return information_of(impl_->method); }

void Learner::begin_round(const world::World& world, std::uint64_t /*seed*/) {
  begin_round(world.scenario().num_uavs());
}

void Learner::begin_round(int num_uavs) {
  // Exploration draws from the learner's own RNGs, which checkpoints carry; the round seed
  // only picks the scenario.
  impl_->pending.assign(static_cast<std::size_t>(num_uavs), Pending{});
}

void Learner::act(const world::World& world, std::vector<world::Action>& actions) {
  impl_->act(world.scenario(), world.costs(), world.observations(), actions);
}

void Learner::act(const world::Scenario& scenario, const world::CostModel& costs,
                  std::span<const world::StationObservation> observations,
                  std::vector<world::Action>& actions) {
  impl_->act(scenario, costs, observations, actions);
}

void Learner::after_step(const world::StepResult& result) { impl_->after_step(result); }

int Learner::station() const { return impl_->only_station; }

void Learner::after_step(const world::World& /*world*/, const world::StepResult& result) {
  impl_->after_step(result);
}

void Learner::set_training(bool training) { impl_->training = training; }
bool Learner::training() const { return impl_->training; }
Method Learner::method() const { return impl_->method; }

const LearnerStats& Learner::stats() const {
  double alpha = 0.0;
  for (const auto& agent : impl_->sac) alpha += agent.alpha();
  impl_->stats.alpha = impl_->sac.empty() ? 0.0 : alpha / static_cast<double>(impl_->sac.size());
  return impl_->stats;
}

std::string Learner::checkpoint() const { return impl_->checkpoint(); }

std::string Learner::round_start() const {
  const bool fits = impl_->rounds_fit();
  std::string out = impl_->checkpoint(fits);
  out.insert(out.begin(), fits ? 'F' : 'C');
  return out;
}

void Learner::rewind(std::string_view round_start) {
  if (round_start.empty()) throw std::invalid_argument("Learner::rewind: no round start");
  const bool fill_only = round_start.front() == 'F';
  impl_->restore(round_start.substr(1), "the learner at the round's start", fill_only);
}

std::uint64_t Learner::fingerprint() const {
  std::ostringstream state(std::ios::binary);
  auto floats = [&state](const std::vector<float>& v) {
    state.write(reinterpret_cast<const char*>(v.data()),
                static_cast<std::streamsize>(v.size() * sizeof(float)));
  };
  for (const auto& agent : impl_->sac) floats(agent.flat_parameters());
  for (const auto& agent : impl_->dqn) floats(agent.flat_parameters());
  for (const auto& buffer : impl_->buffers) buffer.save(state);
  for (const auto& r : impl_->rngs) state << r.engine_state() << ' ';
  state << impl_->stats.decisions << ' ' << impl_->stats.updates << ' ' << impl_->stats.episodes;
  for (const auto& agent : impl_->sac) state << ' ' << agent.alpha();
  return util::fnv1a64(state.str());
}
void Learner::restore(std::string_view checkpoint, std::string_view what) {
  impl_->restore(checkpoint, what);
}
void Learner::save(const std::filesystem::path& path) const {
  util::write_file_atomically(path, checkpoint());
}
void Learner::load(const std::filesystem::path& path) {
  restore(util::read_file(path), path.string());
}

}  // namespace couav::agents
