// `couav security init DIR [--rotate]`: the keystore of couav's participants and clients
// (docs/SECURITY.md, "Keys"; the model is ROS 2's `ros2 security create_keystore` and
// `create_enclave` in one step).
#pragma once

#include "couav/cli/command_line.hpp"

namespace couav::cli {

Command add_security_command(CLI::App& couav);

}  // namespace couav::cli
