// A Start request checked against the services' configuration, as the RunSpec it asks for
// (run_request.hpp). The checks run in a fixed order, so a request with several defects is
// refused for the first one.
#include "run_request.hpp"

#include <stdexcept>
#include <string>

#include "couav/methods/methods.hpp"
#include "couav/util/wire.hpp"

namespace couav::fleet_sim {

RunSpec run_spec_of(const control::StartRequest& request, const config::Config& cfg) {
  RunSpec s;
  try {
    s.method = methods::method_info(request.method()).name;
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("method: ") + e.what());
  }
  if (!request.run_id().empty()) {
    if (auto problem = util::run_id_problem(request.run_id()); !problem.empty()) {
      throw std::invalid_argument(problem);
    }
  }
  if (request.episodes() > 10'000'000U) throw std::invalid_argument("episodes: above 1e7");
  if (request.eval_episodes() > 10'000'000U) {
    throw std::invalid_argument("eval_episodes: above 1e7");
  }
  if (request.scale() < 0 || request.scale() > 100000) {
    throw std::invalid_argument("scale: " + std::to_string(request.scale()) +
                                " is not a number of tasks in [1, 100000] (0: config)");
  }
  // The station agents build each scenario from their own configuration, so a run cannot
  // change the scale alone: a scale other than the configured one would make every station
  // reject every observation. Reconfigure all the services instead.
  if (request.scale() > 0 && request.scale() != cfg.world.num_tasks) {
    throw std::invalid_argument(
        "scale: " + std::to_string(request.scale()) +
        " differs from world.num_tasks = " + std::to_string(cfg.world.num_tasks) +
        " of the services' configuration; configure every service with --set world.num_tasks=" +
        std::to_string(request.scale()) + " instead (0: the configured scale)");
  }
  s.train_episodes = static_cast<int>(request.episodes());
  s.eval_episodes = static_cast<int>(request.eval_episodes());
  s.seed = request.seed() != 0 ? request.seed() : cfg.seed;
  s.eval_seed = request.eval_seed();
  return s;
}

}  // namespace couav::fleet_sim
