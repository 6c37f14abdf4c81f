# The quickstart's HRE baseline (scripts/quickstart.py reads this file): from the same pi_0, the same steps as RLHG.
rlhg/Tag-v0:
  n_envs: 4
  n_timesteps: !!float 1e5
  human_learning_rate: !!float 1e-3
  env_kwargs:
    partner: novice

rlhg/CoinShare-v0:
  n_envs: 4
  n_timesteps: !!float 8e4
  human_learning_rate: !!float 1e-3
