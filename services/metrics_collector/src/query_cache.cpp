// The Query reply cache (query_cache.hpp).
#include "couav/metrics_collector/query_cache.hpp"

namespace couav::metrics_collector {

std::array<std::uint64_t, 3> QueryCache::basis_of(const control::QueryRequest& request,
                                                  const Counters& counters) {
  const auto source = request.source();
  const bool all = source == control::METRIC_SOURCE_ALL;
  return {all || source == control::METRIC_SOURCE_EPISODE ? counters.rounds.inserted : 0,
          all || source == control::METRIC_SOURCE_TRAINING ? counters.training.inserted : 0,
          all || source == control::METRIC_SOURCE_LINK ? counters.links.inserted : 0};
}

bool QueryCache::find(const control::QueryRequest& request, const Counters& now,
                      control::QueryReply& reply) const {
  const std::string key = request.SerializeAsString();
  const auto basis = basis_of(request, now);
  const std::lock_guard lock(mutex_);
  for (const Entry& e : entries_) {
    if (e.request == key && e.basis == basis) {
      reply.CopyFrom(e.reply);
      return true;
    }
  }
  return false;
}

void QueryCache::keep(const control::QueryRequest& request, const Counters& before,
                      const control::QueryReply& reply) {
  if (reply.rows_size() > kMaxRows) return;
  Entry entry{request.SerializeAsString(), basis_of(request, before), reply};
  const std::lock_guard lock(mutex_);
  std::erase_if(entries_, [&](const Entry& e) { return e.request == entry.request; });
  entries_.push_front(std::move(entry));
  if (entries_.size() > kEntries) entries_.pop_back();
}

}  // namespace couav::metrics_collector
