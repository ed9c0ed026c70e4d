// A node's record of the DDS samples it dropped: counted per topic, and logged once per
// (topic, writer) with the field and reason and the writer's GUID, so that a writer publishing
// malformed samples at every step shows up once in the log and then only in the counts
// (GetStateReply.rejected_samples, RunControl's StatusReply, the collector's /metrics).
// Thread-safe: a node's DDS loops report here while gRPC handlers read the counts.
//
// Topics are the node's own names (transport::topics, a per-station observation topic), never
// text from the wire; `what` may quote the wire and is logged made printable and cut short.
#pragma once

#include <google/protobuf/map.h>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <string_view>
#include <utility>

#include "couav/transport/dds.hpp"

namespace couav::service {

class RejectedSamples {
 public:
  /// Where a log line goes (one call per line, without the newline); the default is stderr.
  using Log = std::function<void(const std::string& line)>;
  /// (topic, writer) pairs logged before the record stops naming new writers (a peer that
  /// makes a new writer per sample must not grow the log or this record without bound).
  static constexpr std::size_t kMaxLoggedWriters = 256;
  /// The longest `what` a log line quotes, in bytes.
  static constexpr std::size_t kMaxReasonBytes = 300;

  /// `node`: the name each log line starts with ("fleet_sim", "station_agent/2").
  explicit RejectedSamples(std::string node, Log log = {});

  /// Makes `topic` appear in counts() at 0 before anything of it is rejected.
  void track(std::string_view topic);
  /// As track(reader.topic()), and counts here the samples the reader drops undecoded (a
  /// payload larger than the type's bound, malformed CDR: transport::Reader::on_refused).
  /// This record must outlive the reader's takes.
  template <class Reader>
  requires requires(Reader& r) { r.on_refused(transport::RefusedSamples{}); }
  void track(Reader& reader) {
    track(reader.topic());
    reader.on_refused([this, topic = reader.topic()](const transport::WriterGuid& writer,
                                                     std::uint64_t samples,
                                                     const std::string& why) {
      reject(topic, writer, "not decodable: " + why, samples);
    });
  }
  /// Counts `samples` dropped samples of `topic` from `writer` (one by default); the first of
  /// each (topic, writer) is logged with `what` (the field and why) and the writer's GUID.
  void reject(std::string_view topic, const transport::WriterGuid& writer, std::string_view what,
              std::uint64_t samples = 1);

  [[nodiscard]] std::map<std::string, std::uint64_t> counts() const;
  [[nodiscard]] std::uint64_t count(std::string_view topic) const;
  /// Copies the counts into a reply's rejected_samples map.
  void put(google::protobuf::Map<std::string, std::uint64_t>& out) const;

 private:
  std::string node_;
  Log log_;
  mutable std::mutex mutex_;
  std::map<std::string, std::uint64_t, std::less<>> counts_;
  std::set<std::pair<std::string, transport::WriterGuid>, std::less<>> logged_;
  bool said_limit_ = false;
};

}  // namespace couav::service
