# The memory study's LSTM pi_0 (sb3_rlhg.study.memory): sb3-contrib's RecurrentPPO on Tag whose AI view is refreshed every 3rd step, with
# the feed-forward pi_0's PPO settings (ppo.yml) and a 64-unit LSTM in front of the actor's and the critic's layers.
rlhg/TagFlicker-v0:
  n_envs: 4
  n_timesteps: 400000
  policy: MlpLstmPolicy
  n_steps: 512
  batch_size: 256
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: 0.0003
  policy_kwargs: "dict(lstm_hidden_size=64)"
  env_kwargs:
    partner: novice
