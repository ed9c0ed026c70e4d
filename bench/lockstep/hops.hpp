// The lockstep benchmark's floor under a step: one sample's round trip through DDS.
#pragma once

#include "common.hpp"

namespace lockstep_bench {

// --- Hops: the floor under a step ------------------------------------------------------------
// A lockstep step has two request/answer round trips on its critical path (fleet_sim ->
// satellite_link -> fleet_sim, then fleet_sim -> stations -> fleet_sim). These time one round
// trip of a sample through the same wrappers and QoS profile: between two threads without DDS
// (the wake-up alone), between two participants of this process, and to an echo process.

constexpr std::string_view kPing = "couav/bench/ping";
constexpr std::string_view kPong = "couav/bench/pong";

// An observation of the default size at step 0 (every UAV deciding), or an empty one.
inline couav::msg::Observation hop_sample(const couav::config::Config& cfg, bool full) {
  couav::msg::Observation m;
  m.run_id("hops");
  if (!full) return m;
  const auto tasks = static_cast<std::size_t>(cfg.world.num_tasks);
  const auto uavs = static_cast<std::size_t>(cfg.world.uavs_per_station);
  m.num_tasks(cfg.world.num_tasks);
  m.uavs().resize(uavs);
  m.collected_since(std::vector<std::int32_t>(tasks, -1));
  m.claimed_since(std::vector<std::int32_t>(tasks, -1));
  m.last_heard_step(
      std::vector<std::int32_t>(static_cast<std::size_t>(cfg.world.num_stations), -1));
  m.deciding_uavs(std::vector<std::int32_t>(uavs, 0));
  m.masks(std::vector<std::uint8_t>(uavs * (tasks + 1), 1));
  m.uav_rewards(std::vector<double>(uavs, 0.0));
  return m;
}

// Answers every ping with the same sample until one with done = true.
inline int echo(std::uint32_t domain, const std::string& profile) {
  tp::Participant participant(domain, profile, tp::default_profiles_file(), "echo");
  tp::Reader<couav::msg::Observation> ping(participant, kPing, tp::profiles::kReliableKeepAll);
  tp::Writer<couav::msg::Observation> pong(participant, kPong, tp::profiles::kReliableKeepAll);
  std::vector<couav::msg::Observation> in;
  for (;;) {
    if (!ping.wait_for_data(std::chrono::seconds(60))) return 1;
    in.clear();
    ping.take_all(in);
    for (const auto& m : in) {
      if (m.done()) return 0;
      pong.write(m);
    }
  }
}

struct Hop {
  double rtt_us = 0.0;    // write -> the echo's answer taken
  double write_us = 0.0;  // the write() call alone
};

// Median round trip through an echo on `domain`, for each sample.
std::vector<Hop> ping_pong(std::uint32_t domain, const std::string& profile,
                           const std::vector<couav::msg::Observation>& samples) {
  tp::Participant participant(domain, profile, tp::default_profiles_file(), "ping");
  tp::Writer<couav::msg::Observation> ping(participant, kPing, tp::profiles::kReliableKeepAll);
  tp::Reader<couav::msg::Observation> pong(participant, kPong, tp::profiles::kReliableKeepAll);
  if (!ping.wait_for_matched(1, std::chrono::seconds(60)) ||
      !pong.wait_for_matched(1, std::chrono::seconds(60))) {
    throw std::runtime_error("hops: the echo did not match");
  }
  std::vector<Hop> hops;
  std::vector<couav::msg::Observation> in;
  for (const auto& sample : samples) {
    std::vector<double> rtt;
    std::vector<double> writes;
    for (int i = 0; i < 2200; ++i) {
      const auto t0 = Clock::now();
      ping.write(sample);
      const auto written = Clock::now();
      in.clear();
      if (!pong.wait_take(in, 1, std::chrono::seconds(10))) {
        throw std::runtime_error("hops: no answer from the echo");
      }
      if (i >= 200) {  // after a warm-up
        rtt.push_back(micros(Clock::now() - t0));
        writes.push_back(micros(written - t0));
      }
    }
    hops.push_back({median(rtt), median(writes)});
  }
  couav::msg::Observation done;
  done.done(true);
  ping.write(done);
  ping.wait_for_acknowledgments(std::chrono::seconds(5));
  return hops;
}

inline double thread_ping_pong() {
  std::mutex mutex;
  std::condition_variable cv;
  int turn = 0;
  constexpr int kRounds = 20000;
  std::thread other([&] {
    for (int i = 0; i < kRounds; ++i) {
      std::unique_lock lock(mutex);
      cv.wait(lock, [&] { return turn == 1; });
      turn = 0;
      cv.notify_all();
    }
  });
  std::vector<double> rtt;
  for (int i = 0; i < kRounds; ++i) {
    const auto t0 = Clock::now();
    std::unique_lock lock(mutex);
    turn = 1;
    cv.notify_all();
    cv.wait(lock, [&] { return turn == 0; });
    rtt.push_back(micros(Clock::now() - t0));
  }
  other.join();
  return median(rtt);
}

// Must run before any thread of this program exists (it forks).
inline void hops(const std::string& self, const couav::config::Config& cfg, std::uint32_t domain) {
  const std::vector<couav::msg::Observation> samples = {hop_sample(cfg, false),
                                                        hop_sample(cfg, true)};
  std::cout << "\nOne round trip, median of 2000 (us): the floor under a step's two round trips\n"
            << "| between | empty sample | observation (step 0) | its write() alone |\n"
            << "|---|---:|---:|---:|\n";
  auto row = [](const std::string& what, const std::vector<Hop>& h) {
    std::cout << "| " << what << " | " << fixed(h[0].rtt_us, 1) << " | " << fixed(h[1].rtt_us, 1)
              << " | " << fixed(h[1].write_us, 1) << " |\n";
  };
  std::vector<std::pair<std::string, std::string>> transports = {
      {std::string(tp::profiles::kParticipantShm),
       "two processes, shared memory + UDP (couav_participant_shm)"},
      {std::string(tp::profiles::kParticipant), "two processes, UDPv4 only (couav_participant)"}};
  for (const auto& [profile, what] : transports) {
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error("fork failed");
    if (pid == 0) {
      close_range(3, ~0U, 0);
      execl(self.c_str(), self.c_str(), "--echo", std::to_string(domain).c_str(), profile.c_str(),
            static_cast<char*>(nullptr));
      _exit(127);
    }
    const auto h = ping_pong(domain, profile, samples);
    int status = 0;
    waitpid(pid, &status, 0);
    row(what, h);
  }
  {
    const std::string pairs(tp::profiles::kParticipant);
    std::thread echo_thread([&] { echo(domain, pairs); });
    const auto h = ping_pong(domain, pairs, samples);
    echo_thread.join();
    row("two participants of one process (intra-process delivery)", h);
  }
  std::cout << "| two threads, condition variable (no DDS) | " << fixed(thread_ping_pong(), 1)
            << " | | |\n"
            << std::flush;
}

}  // namespace lockstep_bench
