#include "couav/cli/security_cli.hpp"

#include <CLI/CLI.hpp>
#include <memory>
#include <ostream>
#include <string>

#include "couav/security/keystore.hpp"
#include "couav/transport/dds_security.hpp"

namespace couav::cli {
namespace {

struct Options {
  std::string dir;
  bool rotate = false;
};

int init(const Options& o, std::ostream& out) {
  const auto report =
      security::init_keystore(o.dir, transport::keystore_spec(transport::couav_grants()), o.rotate);
  for (const auto& file : report.created) out << "created " << file << '\n';
  for (const auto& file : report.kept) out << "kept    " << file << '\n';
  out << "couav security: keystore " << o.dir << " ready (" << transport::couav_grants().size()
      << " enclaves; give --security " << o.dir << " (DDS) and --tls " << o.dir
      << " (gRPC) to every service, --tls to couav ctl)\n";
  return 0;
}

}  // namespace

Command add_security_command(CLI::App& couav) {
  CLI::App* security =
      couav.add_subcommand("security", "keys for DDS Security and TLS (docs/SECURITY.md)");
  security->require_subcommand(1);
  CLI::App* init_app =
      security->add_subcommand("init",
                               "create (or bring up to date) the keystore DIR: two CAs, and one\n"
                               "enclave per participant and for ctl, each with its certificate,\n"
                               "key (0600) and signed governance and permissions; existing keys\n"
                               "are kept unless --rotate");
  auto o = std::make_shared<Options>();
  init_app->add_option("DIR", o->dir, "the keystore folder")->required()->type_name("DIR");
  init_app->add_flag("--rotate", o->rotate, "make every key and certificate anew");
  return {security, [o](std::ostream& out, std::ostream& err) {
            return run_reporting_errors("couav security", err, [&] { return init(*o, out); });
          }};
}

}  // namespace couav::cli
