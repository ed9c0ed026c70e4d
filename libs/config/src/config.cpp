#include "couav/config/config.hpp"

namespace couav::config {

std::string to_string(Density density) {
  switch (density) {
    case Density::kUniform: return "uniform";
    case Density::kClustered: return "clustered";
    case Density::kVarying: return "varying";
  }
  return "unknown";
}

std::string to_string(SatelliteProfile profile) {
  switch (profile) {
    case SatelliteProfile::kIdeal: return "ideal";
    case SatelliteProfile::kGeo: return "geo";
    case SatelliteProfile::kMeo: return "meo";
    case SatelliteProfile::kLeo: return "leo";
  }
  return "unknown";
}

std::string to_string(LinkMode mode) {
  switch (mode) {
    case LinkMode::kSimulated: return "simulated";
    case LinkMode::kWallClock: return "wall_clock";
  }
  return "unknown";
}

std::string to_string(Network network) {
  switch (network) {
    case Network::kMlp: return "mlp";
    case Network::kSlots: return "slots";
  }
  return "unknown";
}

std::string to_string(FeatureScale scale) {
  switch (scale) {
    case FeatureScale::kConfigured: return "configured";
    case FeatureScale::kPhysical: return "physical";
  }
  return "unknown";
}

std::string to_string(LossModel model) {
  switch (model) {
    case LossModel::kNone: return "none";
    case LossModel::kRandom: return "random";
    case LossModel::kGilbertElliott: return "gilbert_elliott";
  }
  return "unknown";
}

namespace {

template <class E, std::size_t N>
std::optional<E> named(const std::array<E, N>& all, std::string_view name) {
  for (const E value : all) {
    if (to_string(value) == name) return value;
  }
  return std::nullopt;
}

}  // namespace

std::optional<SatelliteProfile> satellite_profile_from_string(std::string_view name) {
  return named(kSatelliteProfiles, name);
}

std::optional<LinkMode> link_mode_from_string(std::string_view name) {
  return named(kLinkModes, name);
}

std::optional<LossModel> loss_model_from_string(std::string_view name) {
  return named(kLossModels, name);
}

}  // namespace couav::config
