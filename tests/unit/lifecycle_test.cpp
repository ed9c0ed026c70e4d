// The managed-node lifecycle of libs/service on its own: legal and illegal transitions, a hook
// that throws leaves the state as it was, the exception -> gRPC status mapping, and the worker
// thread started and stopped from different threads (as an RPC's thread and a signal's do).
#include "couav/service/lifecycle.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <future>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace {

using couav::service::Lifecycle;
using couav::service::State;

TEST(Lifecycle, FollowsTheManagedNodeStatesAndRefusesIllegalTransitionsNamingBoth) {
  std::vector<std::string> calls;
  Lifecycle node(
      "test/0", "test",
      {.on_configure = [&](const couav::config::Config&) { calls.emplace_back("configure"); },
       .on_activate = [&] { calls.emplace_back("activate"); },
       .on_deactivate = [&] { calls.emplace_back("deactivate"); },
       .on_cleanup = [&] { calls.emplace_back("cleanup"); },
       .on_shutdown = [&] { calls.emplace_back("shutdown"); },
       // What a node announces: after each transition, with the configuration it now has.
       .on_changed =
           [&](State state, const couav::config::Config& cfg) {
             calls.emplace_back("-> " + couav::service::to_string(state) + " seed " +
                                std::to_string(cfg.seed));
           }});
  EXPECT_EQ(node.state(), State::kUnconfigured);
  try {
    node.activate();
    FAIL() << "activate from unconfigured was accepted";
  } catch (const std::logic_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("inactive"), std::string::npos) << what;
    EXPECT_NE(what.find("unconfigured"), std::string::npos) << what;
  }
  couav::config::Config seeded;
  seeded.seed = 5;
  node.configure(seeded);
  EXPECT_EQ(node.state(), State::kInactive);
  EXPECT_THROW(node.configure(couav::config::Config{}), std::logic_error);
  node.activate();
  EXPECT_EQ(node.state(), State::kActive);
  EXPECT_THROW(node.cleanup(), std::logic_error);
  node.deactivate();
  node.cleanup();
  EXPECT_EQ(node.state(), State::kUnconfigured);
  node.configure(couav::config::Config{});
  node.activate();
  node.shutdown();  // from active: deactivates first
  EXPECT_EQ(node.state(), State::kFinalized);
  node.shutdown();  // idempotent
  EXPECT_EQ(calls, (std::vector<std::string>{"configure", "-> inactive seed 5", "activate",
                                             "-> active seed 5", "deactivate", "-> inactive seed 5",
                                             "cleanup", "-> unconfigured seed 5", "configure",
                                             "-> inactive seed 1", "activate", "-> active seed 1",
                                             "deactivate", "shutdown", "-> finalized seed 1"}));
  node.notify();  // the current state again, as a node's first announcement
  EXPECT_EQ(calls.back(), "-> finalized seed 1");
  EXPECT_EQ(calls.size(), 16U);
}

TEST(Lifecycle, AHookThatThrowsLeavesTheStateAndTheConfigurationAsTheyWere) {
  bool refuse = true;
  Lifecycle node("test/0", "test",
                 {.on_configure =
                      [&](const couav::config::Config& cfg) {
                        if (cfg.seed == 99) throw std::invalid_argument("seed: 99 is refused");
                      },
                  .on_activate =
                      [&] {
                        if (refuse) throw std::runtime_error("not ready");
                      },
                  .on_deactivate = {},
                  .on_cleanup = {},
                  .on_shutdown = {},
                  .on_changed = {}});
  couav::config::Config bad;
  bad.seed = 99;
  EXPECT_THROW(node.configure(bad), std::invalid_argument);
  EXPECT_EQ(node.state(), State::kUnconfigured);
  couav::config::Config good;
  good.seed = 7;
  node.configure(good);
  EXPECT_THROW(node.activate(), std::runtime_error);
  EXPECT_EQ(node.state(), State::kInactive);
  EXPECT_EQ(node.config().seed, 7U);
  refuse = false;
  node.activate();
  EXPECT_EQ(node.state(), State::kActive);
}

TEST(Lifecycle, ConfigureFromYamlNamesTheBadKeyAsInvalidArgument) {
  Lifecycle node("test/0", "test", {});
  try {
    node.configure("world:\n  num_tasks: 110\n", {"world.no_such_key=1"});
    FAIL() << "an unknown key was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_key"), std::string::npos) << e.what();
  }
  EXPECT_EQ(node.state(), State::kUnconfigured);
}

TEST(Lifecycle, ExceptionsMapToTheirGrpcCodesKeepingTheMessage) {
  const auto invalid = couav::service::status_of(std::invalid_argument("seed: bad"));
  EXPECT_EQ(invalid.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(invalid.error_message(), "seed: bad");
  EXPECT_EQ(couav::service::status_of(std::logic_error("needs state active")).error_code(),
            grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_EQ(couav::service::status_of(std::runtime_error("disk full")).error_code(),
            grpc::StatusCode::INTERNAL);
}

// Waits for the rounds of a WorkerThread test; a deadlock fails the test instead of hanging it
// (the stuck threads cannot be joined, and a return would hang in the future's destructor).
void finish_or_fail_on_deadlock(std::future<void>& rounds) {
  if (rounds.wait_for(std::chrono::seconds(120)) != std::future_status::ready) {
    std::fprintf(stderr, "FAILED: a stop() racing a start() never returned (deadlock)\n");
    std::fflush(stderr);
    std::_Exit(1);
  }
}

// An RPC's thread starts the loop while another thread (a signal's) stops it, at the same time,
// over and over; then the owner stops it. Every loop started is joined and none runs after the
// last stop() returns. Without the worker's own lock, the two threads race on its std::thread
// (ThreadSanitizer reports it in CI; a join of the same thread twice can crash). With the flag
// cleared before the lock, a start() between the two left the stop joining a loop told to run:
// a deadlock seen in CI (this test then hung in 4 of its first 5 runs), so
// the rounds run under a watchdog that fails the test instead of hanging.
TEST(WorkerThread, StartedAndStoppedFromDifferentThreadsAtOnce) {
  couav::service::WorkerThread worker;
  std::atomic<int> running{0};
  std::atomic<int> bad_round{-1};
  auto rounds = std::async(std::launch::async, [&] {
    for (int i = 0; i < 2000; ++i) {
      std::thread starter([&] {
        worker.start([&] {
          ++running;
          while (worker.running()) std::this_thread::yield();
          --running;
        });
      });
      std::thread stopper([&] { worker.stop(); });
      starter.join();
      stopper.join();
      worker.stop();
      if (running.load() != 0 && bad_round < 0) bad_round = i;
    }
  });
  finish_or_fail_on_deadlock(rounds);
  EXPECT_EQ(bad_round.load(), -1) << "a loop still ran after stop() returned";
}

// A loop is running (and polls slowly, as the services' loops do between DDS waits) when one
// thread stops it and another starts a new one: the stop ends the loop it took even if the
// start set the flag again before that loop polled, and the new loop runs until the last stop.
// With one shared flag, the old loop missed its stop and the stopping thread hung in its join.
TEST(WorkerThread, AStopRacingAStartEndsTheLoopItTookAndLeavesTheNewOne) {
  couav::service::WorkerThread worker;
  std::atomic<int> running{0};
  auto loop = [&] {
    ++running;
    while (worker.running()) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    --running;
  };
  std::atomic<int> bad_round{-1};
  auto rounds = std::async(std::launch::async, [&] {
    for (int i = 0; i < 100; ++i) {
      worker.start(loop);
      while (running.load() == 0) std::this_thread::yield();
      std::thread stopper([&] { worker.stop(); });
      std::thread starter([&] { worker.start(loop); });
      stopper.join();
      starter.join();
      worker.stop();
      if (running.load() != 0 && bad_round < 0) bad_round = i;
    }
  });
  finish_or_fail_on_deadlock(rounds);
  EXPECT_EQ(bad_round.load(), -1) << "a loop still ran after the last stop() returned";
}

// Two stops at once: both return only once the loop has ended, also the one that found the
// thread already taken by the other.
TEST(WorkerThread, EveryStopReturnsOnlyOnceTheLoopHasEnded) {
  couav::service::WorkerThread worker;
  for (int i = 0; i < 20; ++i) {
    std::atomic<bool> ended{false};
    std::atomic<bool> started{false};
    worker.start([&] {
      started = true;
      while (worker.running()) std::this_thread::yield();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));  // a slow way out
      ended = true;
    });
    while (!started) std::this_thread::yield();
    std::atomic<int> early{0};
    std::vector<std::thread> stoppers;
    for (int k = 0; k < 2; ++k) {
      stoppers.emplace_back([&] {
        worker.stop();
        if (!ended) ++early;
      });
    }
    for (auto& t : stoppers) t.join();
    EXPECT_EQ(early.load(), 0) << "round " << i << ": a stop returned before the loop ended";
  }
}

}  // namespace
