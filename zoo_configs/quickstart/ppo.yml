# The quickstart's pi_0 (scripts/quickstart.py reads this file; rl-zoo3 schema): PPO on the task reward with the
# human partner. The budgets are the quickstart's (about 5 minutes on Tag), not tuned.
rlhg/Tag-v0:
  n_envs: 4
  n_timesteps: !!float 2e5
  policy: MlpPolicy
  n_steps: 512
  batch_size: 256
  n_epochs: 4
  learning_rate: !!float 3e-4
  ent_coef: 0.01
  env_kwargs:
    partner: novice

rlhg/CoinShare-v0:
  n_envs: 4
  n_timesteps: !!float 4e4
  policy: MlpPolicy
  n_steps: 256
  batch_size: 256
  n_epochs: 4
  learning_rate: !!float 1e-3
