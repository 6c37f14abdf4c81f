# The quickstart's RLHG fine-tuning (scripts/quickstart.py reads this file): from pi_0, whose PPO hyperparameters
# it keeps (RLHG.from_pretrained); Stage I for primitive_value_timesteps, then n_timesteps of Stage II.
# human_learning_rate 1e-3 with 10 Stage I epochs: see docs/results.md (V_phi's explained variance).
rlhg/Tag-v0:
  n_envs: 4
  n_timesteps: !!float 1e5
  primitive_value_timesteps: 30000
  human_learning_rate: !!float 1e-3
  primitive_value_epochs: 10
  env_kwargs:
    partner: novice

rlhg/CoinShare-v0:
  n_envs: 4
  n_timesteps: !!float 8e4
  primitive_value_timesteps: 30000
  human_learning_rate: !!float 1e-3
  primitive_value_epochs: 10
