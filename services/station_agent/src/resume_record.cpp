#include "resume_record.hpp"

#include <charconv>
#include <map>
#include <sstream>
#include <stdexcept>

#include "couav/util/wire.hpp"

namespace couav::station_agent {
namespace {

constexpr std::string_view kHeader = "couav-resume 1";
constexpr std::size_t kMaxBytes = 4096;

template <class T>
T number_of(const std::string& value, const std::string& field) {
  T out{};
  const auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), out);
  if (error != std::errc() || end != value.data() + value.size()) {
    throw std::invalid_argument(field + ": '" + value.substr(0, 32) + "' is not a number");
  }
  return out;
}

}  // namespace

std::string to_text(const ResumeRecord& r) {
  std::ostringstream out;
  out << kHeader << "\nrun_id " << r.run_id << "\ntraining " << (r.training ? 1 : 0) << "\nepisode "
      << r.episode << "\nepisodes_trained " << r.episodes_trained << "\nconfig_fingerprint "
      << r.config_fingerprint << "\n";
  return out.str();
}

ResumeRecord parse_resume_record(std::string_view text, std::string_view what) {
  const std::string where(what);
  if (text.size() > kMaxBytes) {
    throw std::invalid_argument(where + ": " + std::to_string(text.size()) +
                                " bytes, more than a resume record's " + std::to_string(kMaxBytes));
  }
  std::istringstream in{std::string(text)};
  std::string line;
  if (!std::getline(in, line) || line != kHeader) {
    throw std::invalid_argument(where + ": the first line is not '" + std::string(kHeader) + "'");
  }
  std::map<std::string, std::string> fields;
  while (std::getline(in, line)) {
    const auto space = line.find(' ');
    const std::string name = line.substr(0, space);
    if (space == std::string::npos || !fields.emplace(name, line.substr(space + 1)).second) {
      throw std::invalid_argument(where + ": line '" + line.substr(0, 32) +
                                  "' is not a 'name value' line of a field given once");
    }
  }
  auto field = [&](const char* name) {
    const auto it = fields.find(name);
    if (it == fields.end()) throw std::invalid_argument(where + ": no " + name);
    return it->second;
  };
  ResumeRecord r;
  r.run_id = field("run_id");
  if (auto problem = util::run_id_problem(r.run_id, where + ": run_id"); !problem.empty()) {
    throw std::invalid_argument(problem);
  }
  const int training = number_of<int>(field("training"), where + ": training");
  if (training != 0 && training != 1) {
    throw std::invalid_argument(where + ": training must be 0 or 1");
  }
  r.training = training == 1;
  r.episode = number_of<int>(field("episode"), where + ": episode");
  if (r.episode < 0) throw std::invalid_argument(where + ": episode is negative");
  r.episodes_trained =
      number_of<std::uint64_t>(field("episodes_trained"), where + ": episodes_trained");
  r.config_fingerprint =
      number_of<std::uint64_t>(field("config_fingerprint"), where + ": config_fingerprint");
  if (fields.size() != 5) throw std::invalid_argument(where + ": a field it does not know");
  return r;
}

}  // namespace couav::station_agent
