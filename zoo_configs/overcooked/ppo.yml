# The Overcooked benchmark's PPO (sb3_rlhg.study.overcooked.training, scripts/overcooked_benchmark.py --train):
# Carroll et al. 2019's protocol with this project's PPO: one agent for both seats (random_seats: the seats swap
# cooks each episode with probability 1/2, as overcooked-ai's gym env drew its agent's index), the BC clone of the
# train trials as partner (ppo_bc; the benchmark's ppo_hp passes partner h_proxy), shaped reward on. Unlike 2019, the
# actor starts from the BC clone (2019 trained from scratch for millions of steps; from scratch this PPO made 0.46
# soups after 250k steps on cramped_room). 8 envs: in one process they paid 1.27x over 4 (docs/overcooked_speed.md).
rlhg/Overcooked-cramped_room-v0:
  n_envs: 8
  n_timesteps: 600000
  eval_deterministic: false  # sampled, as 2019 evaluated its PPO agents
  policy: MlpPolicy
  init_policy_from: wrappers/overcooked/models/cramped_room/bc.zip
  n_steps: 400
  batch_size: 800
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: 0.0003
  env_kwargs:
    partner: bc  # the layout's committed BC clone (wrappers/overcooked/models), sampling and unblocking
    reward_shaping: 1.0
    random_seats: true
rlhg/Overcooked-asymmetric_advantages-v0:
  n_envs: 8
  n_timesteps: 600000
  eval_deterministic: false  # sampled, as 2019 evaluated its PPO agents
  policy: MlpPolicy
  init_policy_from: wrappers/overcooked/models/asymmetric_advantages/bc.zip
  n_steps: 400
  batch_size: 800
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: 0.0003
  env_kwargs:
    partner: bc  # the layout's committed BC clone (wrappers/overcooked/models), sampling and unblocking
    reward_shaping: 1.0
    random_seats: true
rlhg/Overcooked-coordination_ring-v0:
  n_envs: 8
  n_timesteps: 600000
  eval_deterministic: false  # sampled, as 2019 evaluated its PPO agents
  policy: MlpPolicy
  init_policy_from: wrappers/overcooked/models/coordination_ring/bc.zip
  n_steps: 400
  batch_size: 800
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: 0.0003
  env_kwargs:
    partner: bc  # the layout's committed BC clone (wrappers/overcooked/models), sampling and unblocking
    reward_shaping: 1.0
    random_seats: true
rlhg/Overcooked-random0-v0:
  n_envs: 8
  n_timesteps: 600000
  eval_deterministic: false  # sampled, as 2019 evaluated its PPO agents
  policy: MlpPolicy
  init_policy_from: wrappers/overcooked/models/random0/bc.zip
  n_steps: 400
  batch_size: 800
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: 0.0003
  env_kwargs:
    partner: bc  # the layout's committed BC clone (wrappers/overcooked/models), sampling and unblocking
    reward_shaping: 1.0
    random_seats: true
rlhg/Overcooked-random3-v0:
  n_envs: 8
  n_timesteps: 600000
  eval_deterministic: false  # sampled, as 2019 evaluated its PPO agents
  policy: MlpPolicy
  init_policy_from: wrappers/overcooked/models/random3/bc.zip
  n_steps: 400
  batch_size: 800
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: 0.0003
  env_kwargs:
    partner: bc  # the layout's committed BC clone (wrappers/overcooked/models), sampling and unblocking
    reward_shaping: 1.0
    random_seats: true
