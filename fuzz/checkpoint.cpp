// The learner's checkpoint reader (Learner::restore: the Restore RPC's and --checkpoint's path).
// The first byte picks the method (checkpoint_learner) and what the rest is: a whole file, seal
// and all, or the payload inside a correct seal, which is what a file forged with the right
// checksum hands the parser. A refused checkpoint throws std::exception and leaves the learner
// exactly as it was (same fingerprint); an accepted one checkpoints and restores again.
// libs/rl (the torch side) comes prebuilt and uninstrumented: the archive's inner parsing is
// fuzzed blind, its crashes and the project's own checks are still seen.
#include <cstddef>
#include <cstdint>
#include <exception>
#include <string>
#include <string_view>

#include "checkpoint_support.hpp"
#include "couav/agents/learner.hpp"
#include "couav/util/files.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  couav::agents::Learner& learner = couav::fuzz::checkpoint_learner(data[0]);
  const std::string_view rest(reinterpret_cast<const char*>(data + 1), size - 1);
  std::string file(rest);
  if (couav::fuzz::checkpoint_input_is_payload(data[0])) {
    file = couav::util::seal(learner.checkpoint().substr(0, 8), rest);
  }
  const std::uint64_t before = learner.fingerprint();
  try {
    learner.restore(file, "fuzz");
  } catch (const std::exception&) {
    couav::fuzz::require(learner.fingerprint() == before, "a refused checkpoint changes nothing");
    return 0;
  }
  const std::string again = learner.checkpoint();
  const std::uint64_t restored = learner.fingerprint();
  learner.restore(again, "fuzz (its own checkpoint)");
  couav::fuzz::require(learner.fingerprint() == restored, "a checkpoint restores to itself");
  return 0;
}
