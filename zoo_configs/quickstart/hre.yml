# The quickstart's HRE baseline (scripts/quickstart.py reads this file): from the same pi_0, the same steps as RLHG.
# Tag: the study v2's budget and HRE's best alpha there (docs/results.md: alpha 4, 4.71 against 4.28 for PPO continued).
rlhg/Tag-v0:
  n_envs: 4
  n_timesteps: !!float 6e4
  alpha: 4.0
  human_learning_rate: !!float 1e-3
  env_kwargs:
    partner: novice

rlhg/CoinShare-v0:
  n_envs: 4
  n_timesteps: !!float 8e4
  human_learning_rate: !!float 1e-3
