// The generated DDS types (idl/couav.idl) and the traits that tie each one to its
// fastddsgen-generated PubSubType, so Writer<T> / Reader<T> need only T.
#pragma once

#include "couav/msg/couavPubSubTypes.h"

namespace couav::transport {

/// PubSubTypeOf<T>::type is the TopicDataType of T. Specialise it for a type generated
/// elsewhere, or pass the PubSubType as Writer / Reader's second template argument.
template <class T>
struct PubSubTypeOf;

#define COUAV_TRANSPORT_PUBSUB(T)             \
  template <>                                 \
  struct PubSubTypeOf<::couav::msg::T> {      \
    using type = ::couav::msg::T##PubSubType; \
  }

COUAV_TRANSPORT_PUBSUB(Clock);
COUAV_TRANSPORT_PUBSUB(UavReport);
COUAV_TRANSPORT_PUBSUB(Observation);
COUAV_TRANSPORT_PUBSUB(GlobalObservation);
COUAV_TRANSPORT_PUBSUB(Action);
COUAV_TRANSPORT_PUBSUB(Actions);
COUAV_TRANSPORT_PUBSUB(News);
COUAV_TRANSPORT_PUBSUB(LinkRequest);
COUAV_TRANSPORT_PUBSUB(Delivery);
COUAV_TRANSPORT_PUBSUB(LinkResponse);
COUAV_TRANSPORT_PUBSUB(Metric);
COUAV_TRANSPORT_PUBSUB(EpisodeMetrics);
COUAV_TRANSPORT_PUBSUB(TrainingMetrics);
COUAV_TRANSPORT_PUBSUB(LinkMetrics);
COUAV_TRANSPORT_PUBSUB(ParticipantInfo);
COUAV_TRANSPORT_PUBSUB(RunEvent);

#undef COUAV_TRANSPORT_PUBSUB

template <class T>
using pubsub_type_t = typename PubSubTypeOf<T>::type;

}  // namespace couav::transport
