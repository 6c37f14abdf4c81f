# The memory study's recurrent RLHG (sb3_rlhg.study.memory): from the LSTM pi_0 (pretrained_agent is set per run),
# the settings of the feed-forward entry of rlhg.yml; the policy and its LSTM come from the pi_0 zip.
rlhg/TagFlicker-v0:
  n_envs: 4
  n_timesteps: 60000
  policy: MlpLstmPolicy
  primitive_value_timesteps: 30000
  primitive_value_epochs: 10
  human_advantage: gain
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
