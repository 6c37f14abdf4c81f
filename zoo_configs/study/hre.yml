# The study's HRE (sb3_rlhg.study reads this file): from the study's pi_0, as many steps as RLHG.

rlhg/KAZ-v0:
  n_envs: 4
  n_timesteps: 150000
  policy: MlpPolicy
  alpha: 2.0
  beta: 0.8
  n_steps: 512
  batch_size: 256
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: 0.0003
  human_learning_rate: 0.001
  env_kwargs:
    partner: novice
    filler: novice
rlhg/Tag-v0:
  n_envs: 4
  n_timesteps: 150000
  policy: MlpPolicy
  alpha: 2.0
  beta: 0.8
  n_steps: 512
  batch_size: 256
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: 0.0003
  human_learning_rate: 0.001
  env_kwargs:
    partner: novice
    filler: novice
rlhg/Overcooked-cramped_room-v0:
  n_envs: 4
  n_timesteps: 100000
  policy: MlpPolicy
  alpha: 2.0
  beta: 0.8
  n_steps: 400
  batch_size: 400
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: 0.0003
  human_learning_rate: 0.001
  env_kwargs:
    partner: bc  # the layout's committed BC clone (wrappers/overcooked/models), sampling its actions
    reward_shaping: 1.0
    random_seats: true  # the seats swap cooks each episode, as the committed pi_0 was trained
    filler: bc
rlhg/Overcooked-coordination_ring-v0:
  n_envs: 4
  n_timesteps: 100000
  policy: MlpPolicy
  alpha: 2.0
  beta: 0.8
  n_steps: 400
  batch_size: 400
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: 0.0003
  human_learning_rate: 0.001
  env_kwargs:
    partner: bc  # the layout's committed BC clone (wrappers/overcooked/models), sampling its actions
    reward_shaping: 1.0
    random_seats: true  # the seats swap cooks each episode, as the committed pi_0 was trained
    filler: bc
rlhg/Overcooked-asymmetric_advantages-v0:
  n_envs: 4
  n_timesteps: 100000
  policy: MlpPolicy
  alpha: 2.0
  beta: 0.8
  n_steps: 400
  batch_size: 400
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: 0.0003
  human_learning_rate: 0.001
  env_kwargs:
    partner: bc  # the layout's committed BC clone (wrappers/overcooked/models), sampling its actions
    reward_shaping: 1.0
    random_seats: true  # the seats swap cooks each episode, as the committed pi_0 was trained
    filler: bc
rlhg/Overcooked-random0-v0:
  n_envs: 4
  n_timesteps: 100000
  policy: MlpPolicy
  alpha: 2.0
  beta: 0.8
  n_steps: 400
  batch_size: 400
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: 0.0003
  human_learning_rate: 0.001
  env_kwargs:
    partner: bc  # the layout's committed BC clone (wrappers/overcooked/models), sampling its actions
    reward_shaping: 1.0
    random_seats: true  # the seats swap cooks each episode, as the committed pi_0 was trained
    filler: bc
rlhg/Overcooked-random3-v0:
  n_envs: 4
  n_timesteps: 100000
  policy: MlpPolicy
  alpha: 2.0
  beta: 0.8
  n_steps: 400
  batch_size: 400
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: 0.0003
  human_learning_rate: 0.001
  env_kwargs:
    partner: bc  # the layout's committed BC clone (wrappers/overcooked/models), sampling its actions
    reward_shaping: 1.0
    random_seats: true  # the seats swap cooks each episode, as the committed pi_0 was trained
    filler: bc
# The memory study (sb3_rlhg.study.memory): Tag whose AI view is refreshed every 3rd step, with the human always (no gate)
rlhg/TagFlicker-v0:
  n_envs: 4
  n_timesteps: 60000
  policy: MlpPolicy
  alpha: 2.0
  beta: 1.0
  n_steps: 512
  batch_size: 256
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: 0.0003
  human_learning_rate: 0.001
  env_kwargs:
    partner: novice
