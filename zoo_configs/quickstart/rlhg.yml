# The quickstart's RLHG fine-tuning (scripts/quickstart.py reads this file): from pi_0, whose PPO hyperparameters
# it keeps (RLHG.from_pretrained); Stage I for primitive_value_timesteps, then n_timesteps of Stage II.
# human_learning_rate 1e-3 with 10 Stage I epochs: see docs/findings.md (V_phi's explained variance).
# Tag starts from the committed pi_0 (zoo_configs/pretrained) and uses the study v2's budget and RLHG's best alpha
# there (docs/results.md: gain at alpha 2 gave the human the most, 4.65 against 4.28 for PPO continued).
rlhg/Tag-v0:
  n_envs: 4
  n_timesteps: !!float 6e4
  alpha: 2.0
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
