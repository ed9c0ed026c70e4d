#include <iostream>
#include <string_view>
#include <vector>

#include "couav/cli/cli.hpp"

int main(int argc, char** argv) {
  const std::vector<std::string_view> args(argv + 1, argv + argc);
  return couav::cli::run_command_line(args, std::cout, std::cerr);
}
