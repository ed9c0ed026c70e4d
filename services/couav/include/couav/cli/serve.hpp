// A service in the foreground (`couav fleet_sim`, `couav station_agent`, ...): the node made,
// configured from the command line through its own Lifecycle API, served until it is shut
// down, and made anew when it asks to be (docs/SECURITY.md, "A handshake that never ends").
#pragma once

#include <memory>
#include <mutex>
#include <ostream>
#include <string>

#include "couav/cli/control_client.hpp"
#include "couav/cli/service_options.hpp"
#include "couav/config/loader.hpp"
#include "couav/service/lifecycle.hpp"
#include "couav/transport/dds_security.hpp"
#include "couav/transport/grpc_tls.hpp"

namespace couav::cli {

// Makes the node (`make(grpc_address)`), configures it with the command line's configuration
// through its own Lifecycle API and activates it, then waits until it is shut down
// (SIGINT/SIGTERM or Lifecycle shutdown). A node that asks to be made anew (its DDS Security
// handshake with a peer it needs stalled, docs/SECURITY.md) is stopped and made again, with a
// new participant, on the same gRPC port.
// `make(grpc_address)` returns a std::unique_ptr to a node with grpc_port(), wait(), stop()
// and restart_requested(). `name` is the participant's ("station_agent/2"); the first line
// written to `out` is "<name>: gRPC on port N (...), DDS domain D ...".
template <class Make>
int serve(const Make& make, const ServiceOptions& o, const std::string& name, std::ostream& out) {
  using Node = typename decltype(make(std::string()))::element_type;
  std::mutex mutex;  // current and terminating: the signal's thread and this one
  Node* current = nullptr;
  bool terminating = false;
  service::on_termination_signal([&] {
    const std::lock_guard lock(mutex);
    terminating = true;
    if (current != nullptr) current->stop();
  });
  std::string bind = o.grpc;  // after the first node: its host and the port it bound
  for (int restarts = 0;; ++restarts) {
    std::unique_ptr<Node> node = make(bind);
    const auto colon = bind.rfind(':');
    const std::string host = colon == std::string::npos ? "" : bind.substr(0, colon);
    const std::string port = std::to_string(node->grpc_port());
    bind = host;  // a restart keeps the host and the port
    bind.append(":").append(port);
    // The node's own address: the host it binds, or loopback for a wildcard.
    const bool wildcard = host.empty() || host == "0.0.0.0" || host == "[::]";
    std::string address = wildcard ? std::string("127.0.0.1") : host;
    address.append(":").append(port);
    {
      const std::lock_guard lock(mutex);
      if (terminating) break;
      current = node.get();
    }
    // The service configures itself as its own client: with TLS, with its own identity.
    ControlClient self(address, transport::client_tls(o.tls, transport::identity_of(name)));
    self.change_state(control::TRANSITION_CONFIGURE, config::dump_yaml(load(o)));
    self.change_state(control::TRANSITION_ACTIVATE);
    if (restarts == 0) {
      out << name << ": gRPC on port " << node->grpc_port()
          << (o.tls.empty() ? " (plaintext)" : " (mutual TLS)") << ", DDS domain " << domain_of(o)
          << (o.security.empty() ? "" : " with DDS Security as " + transport::identity_of(name))
          << std::endl;
    } else {
      out << name << ": started again with a new participant (" << restarts << ")" << std::endl;
    }
    node->wait();
    bool again = false;
    {
      const std::lock_guard lock(mutex);
      again = node->restart_requested() && !terminating;
      current = nullptr;
    }
    node->stop();
    if (!again) break;
  }
  out << name << ": stopped" << std::endl;
  return 0;
}

}  // namespace couav::cli
