#include "couav/cli/service_options.hpp"

#include <CLI/CLI.hpp>
#include <cstdlib>

#include "couav/config/loader.hpp"

namespace couav::cli {

namespace {
constexpr std::uint32_t kMaxDomain = 232;
}  // namespace

void add_participant_options(CLI::App& app, ServiceOptions& o) {
  add_config_options(app, o.config_file, o.overrides);
  add_number_option(app, "--domain", o.domain, 0, kMaxDomain,
                    "DDS domain id (default $COUAV_DDS_DOMAIN, else 0; run: a domain\n"
                    "of its own, the first free from 100)");
  app.add_option("--dds-profile", o.dds_profile,
                 "Fast DDS participant profile (default $COUAV_DDS_PROFILE)")
      ->type_name("NAME");
  app.add_option("--security", o.security,
                 "DDS Security with this keystore (made by `couav security init DIR`):\n"
                 "each participant uses its own enclave (default $COUAV_SECURITY_DIR; none: off)")
      ->envname("COUAV_SECURITY_DIR")
      ->type_name("DIR");
}

void add_tls_option(CLI::App& app, ServiceOptions& o, const std::string& what) {
  app.add_option("--tls", o.tls,
                 "mutual TLS with this keystore (`couav security init DIR`): " + what +
                     "\n(default $COUAV_TLS_DIR; none: plaintext)")
      ->envname(transport::kTlsDirEnv)
      ->type_name("DIR");
}

void add_service_options(CLI::App& app, ServiceOptions& o) {
  add_participant_options(app, o);
  app.add_option("--grpc", o.grpc,
                 "gRPC address of the service (default 127.0.0.1:0 = any port;\n"
                 "the bound address is printed)")
      ->type_name("HOST:PORT");
  add_tls_option(app, o,
                 "the control API presents the service's\n"
                 "enclave and lets in only clients with the ctl identity (and itself)");
  app.add_flag("--insecure", o.insecure,
               "serve the control API in plaintext on a non-loopback --grpc address\n"
               "(refused without it: anyone who reaches the port controls the service)");
}

transport::GrpcSecurity client_security(const ServiceOptions& o) {
  return transport::client_tls(o.tls, o.identity);
}

void add_method_option(CLI::App& app, ServiceOptions& o, const std::string& description) {
  app.add_option("--method", o.method, description)->type_name("NAME");
}

void add_episode_options(CLI::App& app, ServiceOptions& o, const std::string& episodes,
                         const std::string& eval_episodes) {
  constexpr int kMaxEpisodes = 10'000'000;
  add_number_option(app, "--episodes", o.episodes, 0, kMaxEpisodes, episodes);
  add_number_option(app, "--eval-episodes", o.eval_episodes, 0, kMaxEpisodes, eval_episodes);
}

void add_seed_option(CLI::App& app, ServiceOptions& o, const std::string& description) {
  add_number_option(app, "--seed", o.seed, 1, UINT64_MAX, description);
}

config::Config load(const ServiceOptions& o) {
  config::Config cfg =
      o.config_file.empty() ? config::Config{} : config::load_config_file(o.config_file);
  for (const auto& assignment : o.overrides) config::apply_override(cfg, assignment);
  config::validate(cfg);
  return cfg;
}

std::uint32_t domain_of(const ServiceOptions& o) {
  if (o.domain) return *o.domain;
  if (const char* env = std::getenv("COUAV_DDS_DOMAIN"); env != nullptr && *env != '\0') {
    return parse_number<std::uint32_t>(env, "COUAV_DDS_DOMAIN", 0, kMaxDomain);
  }
  return 0;
}

}  // namespace couav::cli
