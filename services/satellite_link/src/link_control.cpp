// The impairment settings of a running link, Toxiproxy style: listing them, setting one by
// its config key, a whole profile or all at once, and going back to the configured ones. Every
// change is validated as the configuration is (config::validate) before it applies, so an
// invalid value changes nothing.
#include "couav/config/loader.hpp"
#include "link_impl.hpp"

namespace couav::satellite_link {
namespace {

// "(command line): satellite.uplink_latency_s: ..." -> "uplink_latency_s: ...".
std::string field_message(std::string message) {
  constexpr std::string_view kPrefix = "(command line): ";
  if (message.starts_with(kPrefix)) message.erase(0, kPrefix.size());
  constexpr std::string_view kSection = "satellite.";
  for (auto at = message.find(kSection); at != std::string::npos; at = message.find(kSection)) {
    message.erase(at, kSection.size());
  }
  return message;
}

bool is_impairment(std::string_view name) { return name != "mode" && name != "seed_stream"; }

const std::vector<config::KeyInfo>& satellite_keys() {
  static const std::vector<config::KeyInfo> keys = config::describe_keys({}, "satellite");
  return keys;
}

std::string leaf(const std::string& key) { return key.substr(key.find('.') + 1); }

void validate_settings(const config::SatelliteParams& params) {
  config::Config probe;
  probe.satellite = params;
  try {
    config::validate(probe);
  } catch (const config::ConfigError& e) {
    throw std::invalid_argument(field_message(e.what()));
  }
}

}  // namespace

void SatelliteLink::Impl::apply(config::SatelliteParams next) {
  validate_settings(next);
  imp = resolve(next);
  settings = std::move(next);
}

std::vector<ImpairmentInfo> SatelliteLink::list_impairments() const {
  config::Config effective;
  effective.satellite = pin(impl_->settings);
  config::Config settings;
  settings.satellite = impl_->settings;
  const std::vector<config::KeyInfo> values = config::describe_keys(effective, "satellite");
  const std::vector<config::KeyInfo> set = config::describe_keys(settings, "satellite");
  std::vector<ImpairmentInfo> out;
  for (std::size_t i = 0; i < values.size(); ++i) {
    const std::string name = leaf(values[i].key);
    if (!is_impairment(name)) continue;
    const config::KeyInfo& k = values[i];
    out.push_back({name, k.value, set[i].value, k.type, k.unit, k.range, k.meaning});
  }
  return out;
}

void SatelliteLink::set_impairment(std::string_view name, std::string_view value) {
  const auto& keys = satellite_keys();
  const bool known = std::any_of(keys.begin(), keys.end(), [&](const config::KeyInfo& k) {
    return leaf(k.key) == name && is_impairment(name);
  });
  if (!known) {
    if (name == "mode" || name == "seed_stream") {
      throw std::invalid_argument(std::string(name) +
                                  ": not an impairment; fixed when the link is configured");
    }
    std::string names;
    for (const config::KeyInfo& k : keys) {
      const std::string n = leaf(k.key);
      if (!is_impairment(n)) continue;
      if (!names.empty()) names += ", ";
      names += n;
    }
    throw std::invalid_argument("\"" + std::string(name) +
                                "\": unknown impairment (known: " + names + ")");
  }
  config::Config scratch;
  scratch.satellite = impl_->settings;
  try {
    config::apply_override(scratch, "satellite." + std::string(name) + "=" + std::string(value));
  } catch (const config::ConfigError& e) {
    throw std::invalid_argument(field_message(e.what()));
  }
  impl_->apply(std::move(scratch.satellite));
}

void SatelliteLink::set_profile(std::string_view name) {
  const std::optional<config::SatelliteProfile> profile =
      config::satellite_profile_from_string(name);
  if (!profile) {
    std::string names;
    for (const config::SatelliteProfile p : config::kSatelliteProfiles) {
      if (!names.empty()) names += '|';
      names += config::to_string(p);
    }
    throw std::invalid_argument("profile: expected one of " + names + ", got \"" +
                                std::string(name) + "\"");
  }
  config::SatelliteParams next = impl_->settings;
  next.profile = *profile;
  for (config::SatelliteDirectionParams* d : {&next.uplink, &next.downlink}) {
    config::SatelliteDirectionParams cleared;
    cleared.outages = std::move(d->outages);
    *d = std::move(cleared);
  }
  impl_->apply(std::move(next));
}

void SatelliteLink::set_settings(const config::SatelliteParams& settings) {
  if (settings.mode != impl_->settings.mode) {
    throw std::invalid_argument("mode: " + config::to_string(settings.mode) +
                                " differs from the running link's " +
                                config::to_string(impl_->settings.mode) + "; not an impairment");
  }
  if (settings.seed_stream != impl_->settings.seed_stream) {
    throw std::invalid_argument("seed_stream: " + std::to_string(settings.seed_stream) +
                                " differs from the running link's; not an impairment");
  }
  impl_->apply(settings);
}

void SatelliteLink::reset_impairments() { impl_->apply(impl_->configured); }

const config::SatelliteParams& SatelliteLink::settings() const { return impl_->settings; }

const LinkImpairments& SatelliteLink::impairments() const { return impl_->imp; }

}  // namespace couav::satellite_link
