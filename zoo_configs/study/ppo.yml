# The study's pi_0 (sb3_rlhg.study reads this file): PPO with the training partner; n_timesteps is the pretraining budget.

rlhg/KAZ-v0:
  n_envs: 4
  n_timesteps: 300000
  eval_deterministic: false  # sampled, as the study evaluates this game (argmax misleads here)
  policy: MlpPolicy
  n_steps: 512
  batch_size: 256
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: 0.0003
  env_kwargs:
    partner: novice
rlhg/Tag-v0:
  n_envs: 4
  n_timesteps: 300000
  policy: MlpPolicy
  n_steps: 512
  batch_size: 256
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: 0.0003
  env_kwargs:
    partner: novice
rlhg/Overcooked-cramped_room-v0:
  n_envs: 4
  n_timesteps: 250000
  eval_deterministic: false  # sampled, as the study evaluates this game (argmax misleads here)
  policy: MlpPolicy
  init_policy_from: wrappers/overcooked/models/cramped_room/bc.zip
  n_steps: 400
  batch_size: 400
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: 0.0003
  env_kwargs:
    partner: bc  # the layout's committed BC clone (wrappers/overcooked/models), sampling its actions
    reward_shaping: 1.0
    random_seats: true  # the seats swap cooks each episode, as the committed pi_0 was trained
rlhg/Overcooked-coordination_ring-v0:
  n_envs: 4
  n_timesteps: 250000
  eval_deterministic: false  # sampled, as the study evaluates this game (argmax misleads here)
  policy: MlpPolicy
  init_policy_from: wrappers/overcooked/models/coordination_ring/bc.zip
  n_steps: 400
  batch_size: 400
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: 0.0003
  env_kwargs:
    partner: bc  # the layout's committed BC clone (wrappers/overcooked/models), sampling its actions
    reward_shaping: 1.0
    random_seats: true  # the seats swap cooks each episode, as the committed pi_0 was trained
rlhg/Overcooked-asymmetric_advantages-v0:
  n_envs: 4
  n_timesteps: 250000
  eval_deterministic: false  # sampled, as the study evaluates this game (argmax misleads here)
  policy: MlpPolicy
  init_policy_from: wrappers/overcooked/models/asymmetric_advantages/bc.zip
  n_steps: 400
  batch_size: 400
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: 0.0003
  env_kwargs:
    partner: bc  # the layout's committed BC clone (wrappers/overcooked/models), sampling its actions
    reward_shaping: 1.0
    random_seats: true  # the seats swap cooks each episode, as the committed pi_0 was trained
rlhg/Overcooked-random0-v0:
  n_envs: 4
  n_timesteps: 250000
  eval_deterministic: false  # sampled, as the study evaluates this game (argmax misleads here)
  policy: MlpPolicy
  init_policy_from: wrappers/overcooked/models/random0/bc.zip
  n_steps: 400
  batch_size: 400
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: 0.0003
  env_kwargs:
    partner: bc  # the layout's committed BC clone (wrappers/overcooked/models), sampling its actions
    reward_shaping: 1.0
    random_seats: true  # the seats swap cooks each episode, as the committed pi_0 was trained
rlhg/Overcooked-random3-v0:
  n_envs: 4
  n_timesteps: 250000
  eval_deterministic: false  # sampled, as the study evaluates this game (argmax misleads here)
  policy: MlpPolicy
  init_policy_from: wrappers/overcooked/models/random3/bc.zip
  n_steps: 400
  batch_size: 400
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: 0.0003
  env_kwargs:
    partner: bc  # the layout's committed BC clone (wrappers/overcooked/models), sampling its actions
    reward_shaping: 1.0
    random_seats: true  # the seats swap cooks each episode, as the committed pi_0 was trained
# The memory study (sb3_rlhg.study.memory): Tag whose AI view is refreshed every 3rd step; the feed-forward pi_0
# (ppo_lstm.yml: the LSTM one)
rlhg/TagFlicker-v0:
  n_envs: 4
  n_timesteps: 400000
  policy: MlpPolicy
  n_steps: 512
  batch_size: 256
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: 0.0003
  env_kwargs:
    partner: novice
