# Learning agents over masked discrete actions: discrete SAC, DQN, replay buffer. torch is a
# PRIVATE dependency of couav_rl's sources; its public header agents.hpp has no torch types.
# losses.hpp (torch) is for the rl sources and their tests only.
# clang 14 cannot compile libtorch 1.13's headers in C++20 mode against GCC 12's libstdc++
# (scripts/lint.sh says why), and the fuzz preset builds with clang: there this library comes
# built by g++ from the release tree, uninstrumented as libtorch itself is (COUAV_PREBUILT_RL,
# set by the fuzz preset; scripts/fuzz.sh builds the release tree first).
set(COUAV_PREBUILT_RL "" CACHE FILEPATH "couav_rl built elsewhere (the fuzz preset's)")
if(COUAV_PREBUILT_RL)
  add_library(couav_rl STATIC IMPORTED GLOBAL)
  set_target_properties(couav_rl PROPERTIES IMPORTED_LOCATION ${COUAV_PREBUILT_RL})
  target_include_directories(couav_rl INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(couav_rl INTERFACE couav::config couav::util ${TORCH_LIBRARIES}
    ${CMAKE_DL_LIBS})
  add_library(couav::rl ALIAS couav_rl)
  return()
endif()
couav_add_library(rl
  SOURCES src/replay_buffer.cpp src/agents.cpp src/losses.cpp src/adam.cpp src/networks.cpp
    src/tensor_archive.cpp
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
