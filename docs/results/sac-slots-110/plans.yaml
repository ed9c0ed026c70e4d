# SAC and DQN with rl.network = slots over 3 training seeds, and the references they are paired with (three plans, run one after the other from the same base configuration; their results folders were merged into one for the report).
# 1. sacslots3:
#   name: sacslots3
#   train_episodes: 400
#   eval_episodes: 50
#   seeds: 3
#   gap_instances: 0
#   units:
#     - {method: sac, scale: 110, variant: slots, set: [rl.network=slots]}
# 2. ref110:
#   name: ref110
#   train_episodes: 400
#   eval_episodes: 50
#   seeds: 3
#   gap_instances: 0
#   units:
#     - {method: alns-reward, scale: 110}
#     - {method: sac, scale: 110}
# 3. dqnslots3:
#   name: dqnslots3
#   train_episodes: 400
#   eval_episodes: 50
#   seeds: 3
#   gap_instances: 0
#   units:
#     - {method: dqn, scale: 110, variant: slots, set: [rl.network=slots]}
