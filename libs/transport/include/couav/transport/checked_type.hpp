// The decoding checks that Fast DDS 2.9 and fastddsgen 2.3 leave out, around a generated
// TopicDataType (docs/INTERFACES.md, "Bounds"). Writer<T> and Reader<T> register every type
// through CheckedType, so no sample reaches a service without them:
// - a payload longer than the type's maximum serialised size (m_typeSize, from the bounds in
//   idl/couav.idl) is refused before anything is decoded. The generated code does not check a
//   sequence's bound; Fast CDR 1.0 refuses any length longer than the bytes left, so with the
//   payload capped a sample can make a reader allocate at most a small multiple of its bound;
// - any Fast CDR exception (a boolean byte other than 0 or 1 throws BadParamException, which
//   the generated code does not catch) refuses the sample instead of escaping from
//   take_next_sample into a service's loop.
// Fast DDS drops a sample whose deserialize returns false and goes on to the next one; the
// refusal is recorded for the taking thread (deserialize runs inside take_next_sample, on the
// thread that takes), so that ReaderCore can report it with the writer's GUID.
#pragma once

#include <fastdds/rtps/common/InstanceHandle.h>
#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstddef>
#include <cstdint>
#include <exception>
#include <mutex>
#include <string>

namespace couav::transport {

/// The bytes a type's maximum serialised size counts for each unbounded IDL string (fastddsgen
/// 2.3): a writer keeps every string it publishes within it, or a full sample of the type could
/// be larger than its readers accept.
inline constexpr std::size_t kMaxStringBytes = 255;

}  // namespace couav::transport

namespace couav::transport::detail {

/// Payloads refused by CheckedType on the calling thread.
struct DecodeRefusals {
  std::uint64_t count = 0;  // refused on this thread so far
  std::string last_reason;  // why the last one was
};
/// This thread's record.
[[nodiscard]] DecodeRefusals& decode_refusals();
/// Counts one refusal on this thread, with its reason.
void refuse_payload(std::string reason);
/// "payload of N bytes, more than the type's maximum of M".
[[nodiscard]] std::string oversized_payload(std::uint32_t length, std::uint32_t max_length);

template <class PubSubT>
class CheckedType final : public PubSubT {
 public:
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    if (payload->length > this->m_typeSize) {
      refuse_payload(oversized_payload(payload->length, this->m_typeSize));
      return false;
    }
    try {
      if (PubSubT::deserialize(payload, data)) return true;
      refuse_payload("a sequence or string longer than the bytes left in the sample");
    } catch (const std::exception& e) {
      refuse_payload(std::string("malformed CDR: ") + e.what());
    }
    return false;
  }

  // The generated getKey computes a keyed sample's instance into the type's one key buffer
  // (m_keyBuffer): two writers' threads, or a writer's and a reader's on one participant,
  // would race on it (ThreadSanitizer saw two announcements of one node do so). One at a time.
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle,
              bool force_md5) override {
    const std::lock_guard lock(key_mutex_);
    return PubSubT::getKey(data, handle, force_md5);
  }

 private:
  std::mutex key_mutex_;
};

}  // namespace couav::transport::detail
