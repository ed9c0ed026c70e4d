// The node base class (libs/service managed_node.hpp) on its own: a node that only counts its
// hooks. The Lifecycle RPCs reach the derived node's hooks, stop() runs on_stop once however
// many threads call it, wait() returns once stopped or shut down over gRPC, and guarded()
// maps what an RPC body throws to its status. The counts of the rejected DDS samples every node
// records show in its GetState.
#include "couav/service/managed_node.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "couav/transport/dds.hpp"

namespace {

using couav::service::ManagedNode;

class CountingNode final : public ManagedNode {
 public:
  explicit CountingNode(std::uint32_t domain)
      : ManagedNode("counting_node", "test", {domain, "127.0.0.1:0", "", "", "", false}) {
    start_serving({});
  }
  ~CountingNode() override { stop(); }

  std::atomic<int> configured{0};
  std::atomic<int> activated{0};
  std::atomic<int> deactivated{0};
  std::atomic<int> shutdowns{0};
  std::atomic<int> stops{0};
  std::atomic<bool> refuse_activation{false};

 protected:
  void on_configure(const couav::config::Config& cfg) override {
    ManagedNode::on_configure(cfg);
    ++configured;
  }
  void on_activate() override {
    if (refuse_activation) throw std::runtime_error("not now");
    ++activated;
  }
  void on_deactivate() override { ++deactivated; }
  void on_shutdown() override { ++shutdowns; }
  void on_stop() override {
    ++stops;
    worker_.stop();
  }

 public:
  // A worker loop that throws what it is given, as a store or a learner might.
  void start_failing_worker(std::string what) {
    worker_.start([what] { throw std::runtime_error(what); }, worker_failure_handler());
  }
  using ManagedNode::worker_failure;

 private:
  couav::service::WorkerThread worker_;
};

// Counts a watchdog's checks (on its thread) for a test that waits for some of them.
class CheckCounter {
 public:
  // One more check; returns how many there have been.
  int count() {
    int checks = 0;
    {
      const std::lock_guard lock(mutex_);
      checks = ++checks_;
    }
    checked_.notify_all();
    return checks;
  }
  // Blocks until there have been `calls` checks (30 s at most).
  void wait_for(int calls) {
    std::unique_lock lock(mutex_);
    checked_.wait_for(lock, std::chrono::seconds(30), [&] { return checks_ >= calls; });
  }

 private:
  std::mutex mutex_;
  std::condition_variable checked_;
  int checks_ = 0;
};

// A node whose handshakes look stalled (stalled_peers overridden) and that misses a peer or not.
class StallingNode final : public ManagedNode {
 public:
  StallingNode(std::uint32_t domain, bool missing)
      : ManagedNode("stalling_node", "test",
                    {domain, "127.0.0.1:0", "", "", "", false, std::chrono::milliseconds(100)}),
        missing_(missing) {
    start_serving({});
  }
  ~StallingNode() override { stop(); }

  // Blocks until the watchdog has asked `calls` times.
  void wait_for_checks(int calls) { checks_.wait_for(calls); }

 protected:
  [[nodiscard]] bool peers_missing() const override { return missing_; }
  std::vector<std::string> stalled_peers(std::chrono::milliseconds age) override {
    EXPECT_EQ(age, std::chrono::milliseconds(100));
    checks_.count();
    return {"01.0f.00.00.00.00.00.00.00.00.00.00"};
  }

 private:
  bool missing_;
  CheckCounter checks_;
};

// A node whose participant left a peer out that resolves now (unreached_peers overridden):
// the peer stays silent for the first `silent_checks` checks (-1: for good), then announces
// itself.
class LeftOutPeerNode final : public ManagedNode {
 public:
  LeftOutPeerNode(std::uint32_t domain, int silent_checks)
      : ManagedNode("left_out_peer_node", "test",
                    {domain, "127.0.0.1:0", "", "", "", false, std::chrono::milliseconds(100)}),
        silent_checks_(silent_checks) {
    start_serving({});
  }
  ~LeftOutPeerNode() override { stop(); }

  void wait_for_checks(int calls) { checks_.wait_for(calls); }

 protected:
  std::vector<std::string> unreached_peers() override {
    const int checks = checks_.count();
    if (silent_checks_ >= 0 && checks > silent_checks_) return {};
    return {"fleet_sim"};
  }

 private:
  int silent_checks_;
  CheckCounter checks_;
};

grpc::Status change(int port, couav::control::Transition transition,
                    couav::control::ChangeStateReply& reply) {
  auto stub = couav::control::Lifecycle::NewStub(
      couav::transport::make_channel("127.0.0.1:" + std::to_string(port)));
  grpc::ClientContext context;
  context.set_deadline(couav::transport::default_deadline());
  couav::control::ChangeStateRequest request;
  request.set_transition(transition);
  return stub->ChangeState(&context, request, &reply);
}

}  // namespace

// A worker loop that dies is reported, not std::terminate: the node logs it, keeps serving its
// RPCs and tells its health checks NOT_SERVING.
TEST(ManagedNode, AWorkerThatThrowsMakesTheNodeNotServingAndKeepsTheProcess) {
  CountingNode node(couav::transport::reserve_free_domain(150));
  const auto channel =
      couav::transport::make_channel("127.0.0.1:" + std::to_string(node.grpc_port()));
  using couav::transport::ServingStatus;
  ServingStatus status = ServingStatus::kUnknown;
  ASSERT_TRUE(couav::transport::health_check(channel, "", status).ok());
  ASSERT_EQ(status, ServingStatus::kServing);
  node.start_failing_worker("database is locked");
  for (int i = 0; i < 200 && node.worker_failure().empty(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));  // the loop's own thread
  }
  EXPECT_EQ(node.worker_failure(), "database is locked");
  ASSERT_TRUE(couav::transport::health_check(channel, "", status).ok());
  EXPECT_EQ(status, ServingStatus::kNotServing);
  couav::control::ChangeStateReply reply;
  EXPECT_TRUE(change(node.grpc_port(), couav::control::TRANSITION_CONFIGURE, reply).ok());
}

TEST(ManagedNode, TheLifecycleRpcsReachTheDerivedNodesHooks) {
  CountingNode node(couav::transport::reserve_free_domain(150));
  ASSERT_GT(node.grpc_port(), 0);
  couav::control::ChangeStateReply reply;
  ASSERT_TRUE(change(node.grpc_port(), couav::control::TRANSITION_CONFIGURE, reply).ok());
  EXPECT_EQ(node.configured, 1);
  // A hook that throws: the state stays, the status is the exception's (status_of).
  node.refuse_activation = true;
  const auto refused = change(node.grpc_port(), couav::control::TRANSITION_ACTIVATE, reply);
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::INTERNAL) << refused.error_message();
  EXPECT_NE(refused.error_message().find("not now"), std::string::npos);
  node.refuse_activation = false;
  ASSERT_TRUE(change(node.grpc_port(), couav::control::TRANSITION_ACTIVATE, reply).ok());
  EXPECT_EQ(node.activated, 1);
  // Shutdown from the active state deactivates first, then ends the node's wait().
  std::thread waiter([&] { node.wait(); });
  ASSERT_TRUE(change(node.grpc_port(), couav::control::TRANSITION_SHUTDOWN, reply).ok());
  waiter.join();
  EXPECT_EQ(node.deactivated, 1);
  EXPECT_EQ(node.shutdowns, 1);
}

TEST(ManagedNode, StopRunsItsHookOnceFromAnyNumberOfThreadsAndEndsTheWait) {
  CountingNode node(couav::transport::reserve_free_domain(150));
  std::atomic<bool> waited{false};
  std::thread waiter([&] {
    node.wait();
    waited = true;
  });
  std::vector<std::thread> stoppers;
  for (int i = 0; i < 4; ++i) stoppers.emplace_back([&] { node.stop(); });
  for (auto& t : stoppers) t.join();
  waiter.join();
  EXPECT_TRUE(waited);
  EXPECT_TRUE(node.stopped());
  EXPECT_EQ(node.stops, 1);
  node.stop();
  EXPECT_EQ(node.stops, 1);
}

TEST(ManagedNode, GuardedMapsWhatTheBodyThrowsToItsStatus) {
  using couav::service::guarded;
  EXPECT_TRUE(guarded([] { return grpc::Status::OK; }).ok());
  EXPECT_EQ(
      guarded([]() -> grpc::Status { throw std::invalid_argument("seed: NaN"); }).error_code(),
      grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(guarded([]() -> grpc::Status { throw std::logic_error("not active"); }).error_code(),
            grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_EQ(guarded([]() -> grpc::Status { throw 42; }).error_code(), grpc::StatusCode::INTERNAL);
}

// Every node's Lifecycle GetState carries its counts, so `couav ctl state` shows them.
TEST(ManagedNode, GetStateReportsTheRejectedSamplesByTopic) {
  CountingNode node(couav::transport::reserve_free_domain(150));
  node.rejected_samples().track("couav/link/request");
  const couav::transport::WriterGuid writer{};
  node.rejected_samples().reject("couav/actions", writer, "bad");
  node.rejected_samples().reject("couav/actions", writer, "bad");
  auto stub = couav::control::Lifecycle::NewStub(
      couav::transport::make_channel("127.0.0.1:" + std::to_string(node.grpc_port())));
  grpc::ClientContext context;
  context.set_deadline(couav::transport::default_deadline());
  couav::control::GetStateReply reply;
  ASSERT_TRUE(stub->GetState(&context, couav::control::GetStateRequest{}, &reply).ok());
  const std::map<std::string, std::uint64_t> counts(reply.rejected_samples().begin(),
                                                    reply.rejected_samples().end());
  EXPECT_EQ(counts, (std::map<std::string, std::uint64_t>{{"couav/actions", 2},
                                                          {"couav/link/request", 0}}));
}

// The way past the Fast DDS 2.9.1 handshake stall (docs/SECURITY.md): a node that misses a peer
// while a handshake stays pending asks to be made anew, and its wait() returns for that.
TEST(ManagedNode, AStalledHandshakeWhileAPeerIsMissingAsksForANewNode) {
  StallingNode node(couav::transport::reserve_free_domain(150), /*missing=*/true);
  node.wait();  // returns: the watchdog asked for a restart
  EXPECT_TRUE(node.restart_requested());
  EXPECT_FALSE(node.stopped());
}

// A stalled handshake with a peer it does not need (fleet_sim's default, or every peer
// matched) changes nothing.
TEST(ManagedNode, AStalledHandshakeWithEveryPeerMatchedChangesNothing) {
  StallingNode node(couav::transport::reserve_free_domain(150), /*missing=*/false);
  node.wait_for_checks(3);
  EXPECT_FALSE(node.restart_requested());
}

// Two peers made before each other's names resolved never match: the node asks to be made
// anew, with the peer as an initial peer, once the peer resolves and stays silent.
TEST(ManagedNode, APeerLeftOutThatResolvesButStaysSilentAsksForANewNode) {
  LeftOutPeerNode node(couav::transport::reserve_free_domain(150), /*silent_checks=*/-1);
  node.wait();  // returns: the watchdog asked for a restart
  EXPECT_TRUE(node.restart_requested());
  EXPECT_FALSE(node.stopped());
}

// A left-out peer that announces itself within the grace (it had this node as its peer)
// changes nothing.
TEST(ManagedNode, APeerLeftOutThatAnnouncesItselfWithinTheGraceChangesNothing) {
  LeftOutPeerNode node(couav::transport::reserve_free_domain(150), /*silent_checks=*/2);
  node.wait_for_checks(2 + static_cast<int>(couav::service::kUnreachedPeerGrace.count() / 1000) +
                       2);
  EXPECT_FALSE(node.restart_requested());
}
