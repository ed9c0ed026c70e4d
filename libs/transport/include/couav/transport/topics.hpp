// Names of every DDS topic of couav and of the XML QoS profiles they use (docs/INTERFACES.md,
// deploy/dds/profiles.xml). Services use these constants, never string literals, so a topic is
// renamed in one place.
#pragma once

#include <array>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>

namespace couav::transport {

namespace topics {
/// couav::msg::Clock, fleet_sim -> all; reliable_keep_all.
inline constexpr std::string_view kClock = "couav/clock";
/// couav::msg::Observation (key station), fleet_sim -> station_agent; reliable_keep_all. One
/// topic per station (station_topic): DDS Security permissions then let station g read only
/// its own.
inline constexpr std::string_view kObservation = "couav/observation";
/// couav::msg::GlobalObservation, fleet_sim -> central station_agent; reliable_keep_all.
inline constexpr std::string_view kGlobalObservation = "couav/global_observation";
/// couav::msg::Actions (key station), station_agent -> fleet_sim; reliable_keep_all. One topic
/// per station and one for the central agent (station_topic): DDS Security permissions then
/// let station g write only its own.
inline constexpr std::string_view kActions = "couav/actions";
/// couav::msg::LinkRequest, fleet_sim -> satellite_link; reliable_keep_all.
inline constexpr std::string_view kLinkRequest = "couav/link/request";
/// couav::msg::LinkResponse, satellite_link -> fleet_sim; reliable_keep_all.
inline constexpr std::string_view kLinkResponse = "couav/link/response";
/// couav::msg::EpisodeMetrics, fleet_sim -> metrics_collector; metrics.
inline constexpr std::string_view kEpisodeMetrics = "couav/metrics/episode";
/// couav::msg::TrainingMetrics, station_agent -> metrics_collector; metrics. One topic per
/// station and one for the central agent (station_topic), as kActions.
inline constexpr std::string_view kTrainingMetrics = "couav/metrics/training";
/// couav::msg::LinkMetrics, satellite_link -> metrics_collector; link_metrics.
inline constexpr std::string_view kLinkMetrics = "couav/metrics/link";
/// couav::msg::ParticipantInfo (key participant), every service -> fleet_sim; latest_state.
inline constexpr std::string_view kParticipantInfo = "couav/participant_info";
/// couav::msg::RunEvent, fleet_sim and satellite_link ->
/// metrics_collector; metrics. A run's provenance (docs/SERVICES.md, "Provenance").
inline constexpr std::string_view kRunEvents = "couav/run_events";

/// The roles that have a per-station topic: stations 0-3, and the central agent (-1).
inline constexpr std::array<int, 5> kStationRoles = {0, 1, 2, 3, -1};

/// The position of `role` in kStationRoles (a reader per role is kept in that order); throws
/// std::out_of_range for a role that has no per-station topic.
inline std::size_t station_role_index(int role) {
  for (std::size_t i = 0; i < kStationRoles.size(); ++i) {
    if (kStationRoles[i] == role) return i;
  }
  throw std::out_of_range("no per-station topic for station " + std::to_string(role));
}

/// The topic of station `station` on a per-station topic: "<topic>/<station>" (0..3), or
/// "<topic>/central" for the central agent (station -1).
inline std::string station_topic(std::string_view topic, int station) {
  return std::string(topic) + "/" +
         (station < 0 ? std::string("central") : std::to_string(station));
}

/// The participant name of the station agent of `station`: "station_agent/<station>" (0..3), or
/// "station_agent/central" (-1). Its DDS Security identity is identity_of of it.
inline std::string station_participant(int station) {
  return station_topic("station_agent", station);
}
}  // namespace topics

namespace profiles {
// Participant profiles (select with $COUAV_DDS_PROFILE).
/// UDPv4 only: the default of separate processes (a killed process started again is heard by
/// its peers, which Fast DDS 2.9's shared memory does not give).
inline constexpr std::string_view kParticipant = "couav_participant";
/// Shared memory + UDPv4 (Fast DDS's default transports): processes never killed and restarted.
inline constexpr std::string_view kParticipantShm = "couav_participant_shm";
/// Shared memory only: no socket at all, so nothing off this host reaches the participant. The
/// embedded default (EmbeddedSystem), where every participant is in one process.
inline constexpr std::string_view kParticipantLocal = "couav_participant_local";
inline constexpr std::string_view kParticipantUdp = "couav_participant_udp";
inline constexpr std::string_view kParticipantClient = "couav_participant_client";
inline constexpr std::string_view kDiscoveryServer = "discovery_server";
// Data writer / reader profiles (the same name on both sides).
inline constexpr std::string_view kReliableKeepAll = "reliable_keep_all";
/// The lockstep data plane when every participant is in one process (EmbeddedSystem): there
/// Fast DDS delivers a sample into the reader's history inside write(), so none can be lost and
/// RELIABLE's per-sample heartbeat and acknack only cost time (docs/INTERFACES.md).
inline constexpr std::string_view kInProcessKeepAll = "in_process_keep_all";
inline constexpr std::string_view kMetrics = "metrics";
/// The metrics profile with a writer history of more samples: the link metrics' writer writes
/// one per step with traffic, not one per episode.
inline constexpr std::string_view kLinkMetrics = "link_metrics";
inline constexpr std::string_view kLatestState = "latest_state";
}  // namespace profiles

}  // namespace couav::transport
