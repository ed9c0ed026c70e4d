# Learning agents over masked discrete actions: discrete SAC, DQN, replay buffer. torch is a
# PRIVATE dependency of couav_rl's sources; its public header agents.hpp has no torch types.
# losses.hpp (torch) is for the rl sources and their tests only.
couav_add_library(rl
  SOURCES src/replay_buffer.cpp src/agents.cpp src/losses.cpp src/adam.cpp src/networks.cpp
  PUBLIC_DEPS couav::config couav::util
  PRIVATE_DEPS ${TORCH_LIBRARIES} ${CMAKE_DL_LIBS})
# torch's headers trip -Wshadow and friends: treat them as system headers.
target_include_directories(couav_rl SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
# For tests that include losses.hpp.
add_library(couav_rl_torch INTERFACE)
add_library(couav::rl_torch ALIAS couav_rl_torch)
target_link_libraries(couav_rl_torch INTERFACE couav::rl ${TORCH_LIBRARIES})
# rl_test also checks the private MultiTensorAdam against torch::optim::Adam.
target_include_directories(couav_rl_torch INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_include_directories(couav_rl_torch SYSTEM INTERFACE ${TORCH_INCLUDE_DIRS})
