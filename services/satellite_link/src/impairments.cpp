#include "couav/satellite_link/impairments.hpp"

namespace couav::satellite_link {
namespace {

using config::LossModel;

// Loss in the GEO and MEO presets: a small residual loss, with a Gilbert-Elliott
// parameterisation of the same mean (1e-4 / (1e-4 + 0.1) = 0.1 %, bursts of 10 messages on
// average, rain-fade like) for experiments that switch the model. Design decision.
DirectionImpairments residual_loss(DirectionImpairments d) {
  d.loss_model = LossModel::kRandom;
  d.loss_probability = 0.001;
  d.ge_p_good_to_bad = 1e-4;
  d.ge_p_bad_to_good = 0.1;
  d.ge_loss_good = 0.0;
  d.ge_loss_bad = 1.0;
  return d;
}

// GEO, Inmarsat BGAN class (L band). RFC 2488 §2: 239.6 ms for a ground station - satellite -
// ground station hop under the satellite, 279.0 ms at the edge of coverage, so 120-140 ms per
// direction; 125 ms per direction gives ~250 ms one way (station to station).
// BGAN background IP: ~400 kbit/s shared per beam; Standard IP billed ~6.95 USD per MB.
DirectionImpairments geo() {
  DirectionImpairments d;
  d.latency_s = 0.125;
  d.jitter_s = 0.005;
  d.bandwidth_bps = 400e3;
  d.cost_per_byte = 6.95e-6;
  return residual_loss(d);
}

// MEO, SES O3b class (8 062 km: 26.9 ms per direction at light speed under the satellite). O3b
// quotes ~140 ms round trip = 4 directions, so 35 ms each. Bandwidth: a terminal's share of a
// beam's 600-800 Mbit/s per direction; the price is our assumption between LEO and GEO (O3b
// sells leased capacity, not bytes).
DirectionImpairments meo() {
  DirectionImpairments d;
  d.latency_s = 0.035;
  d.jitter_s = 0.005;
  d.bandwidth_bps = 50e6;
  d.cost_per_byte = 1e-8;
  return residual_loss(d);
}

// LEO, Starlink class (~550 km). Measured round trips of 20-60 ms (Michel et al., IMC 2022:
// median ~50 ms, minimum 20 ms); 10 +- 5 ms per direction gives 40 ms round trip, 20-60 ms at
// the extremes. Losses come in bursts around satellite handovers (Kassem et al., IMC
// 2022): Gilbert-Elliott with p(G->B) = 0.005, p(B->G) = 0.5, about 1 % lost in bursts of 2
// messages on average. Priority plan: 40-220 Mbit/s down, ~0.25 USD per GB (1 TB for 250 USD).
DirectionImpairments leo(double bandwidth_bps) {
  DirectionImpairments d;
  d.latency_s = 0.010;
  d.jitter_s = 0.005;
  d.loss_model = LossModel::kGilbertElliott;
  d.loss_probability = 0.01;
  d.ge_p_good_to_bad = 0.005;
  d.ge_p_bad_to_good = 0.5;
  d.ge_loss_good = 0.0;
  d.ge_loss_bad = 1.0;
  d.bandwidth_bps = bandwidth_bps;
  d.cost_per_byte = 2.5e-10;
  return d;
}

void overlay(DirectionImpairments& d, const config::SatelliteDirectionParams& p) {
  d.latency_s = p.latency_s.value_or(d.latency_s);
  d.jitter_s = p.jitter_s.value_or(d.jitter_s);
  d.loss_model = p.loss_model.value_or(d.loss_model);
  d.loss_probability = p.loss_probability.value_or(d.loss_probability);
  d.ge_p_good_to_bad = p.ge_p_good_to_bad.value_or(d.ge_p_good_to_bad);
  d.ge_p_bad_to_good = p.ge_p_bad_to_good.value_or(d.ge_p_bad_to_good);
  d.ge_loss_good = p.ge_loss_good.value_or(d.ge_loss_good);
  d.ge_loss_bad = p.ge_loss_bad.value_or(d.ge_loss_bad);
  d.bandwidth_bps = p.bandwidth_bps.value_or(d.bandwidth_bps);
  d.cost_per_byte = p.cost_per_byte.value_or(d.cost_per_byte);
  d.cost_per_message = p.cost_per_message.value_or(d.cost_per_message);
  d.outages = p.outages;
}

config::SatelliteDirectionParams settings_of(const DirectionImpairments& d) {
  config::SatelliteDirectionParams p;
  p.latency_s = d.latency_s;
  p.jitter_s = d.jitter_s;
  p.loss_model = d.loss_model;
  p.loss_probability = d.loss_probability;
  p.ge_p_good_to_bad = d.ge_p_good_to_bad;
  p.ge_p_bad_to_good = d.ge_p_bad_to_good;
  p.ge_loss_good = d.ge_loss_good;
  p.ge_loss_bad = d.ge_loss_bad;
  p.bandwidth_bps = d.bandwidth_bps;
  p.cost_per_byte = d.cost_per_byte;
  p.cost_per_message = d.cost_per_message;
  p.outages = d.outages;
  return p;
}

}  // namespace

LinkImpairments profile_impairments(config::SatelliteProfile profile) {
  switch (profile) {
    case config::SatelliteProfile::kIdeal: return {};
    case config::SatelliteProfile::kGeo: return {geo(), geo()};
    case config::SatelliteProfile::kMeo: return {meo(), meo()};
    case config::SatelliteProfile::kLeo: return {leo(20e6), leo(100e6)};
  }
  return {};
}

LinkImpairments resolve(const config::SatelliteParams& params) {
  LinkImpairments link = profile_impairments(params.profile);
  overlay(link.uplink, params.uplink);
  overlay(link.downlink, params.downlink);
  return link;
}

config::SatelliteParams pin(const config::SatelliteParams& params) {
  const LinkImpairments link = resolve(params);
  config::SatelliteParams pinned = params;
  pinned.uplink = settings_of(link.uplink);
  pinned.downlink = settings_of(link.downlink);
  return pinned;
}

double gilbert_elliott_loss_rate(const DirectionImpairments& d) {
  const double sum = d.ge_p_good_to_bad + d.ge_p_bad_to_good;
  if (sum <= 0.0) return d.ge_loss_good;  // starts good and stays there
  const double pi_bad = d.ge_p_good_to_bad / sum;
  return pi_bad * d.ge_loss_bad + (1.0 - pi_bad) * d.ge_loss_good;
}

}  // namespace couav::satellite_link
