// couavctl: the control client alone (healthchecks, scripts, the compose runner).
#include <iostream>
#include <string_view>
#include <vector>

#include "couav/cli/ctl.hpp"

int main(int argc, char** argv) {
  std::vector<std::string_view> args(argv, argv + argc);
  args[0] = "ctl";
  return couav::cli::ctl_main(args, std::cout, std::cerr);
}
