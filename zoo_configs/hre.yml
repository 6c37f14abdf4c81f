# HRE, the RLHG paper's baseline (PPO on the task advantage + alpha * (G^H - V_H)): no Stage I, no V_phi.
#   pretrained_agent           pi_0's zip (ppo_pretrain.yml, run with -f logs/pretrain; ppo.yml's PPO continued starts
#                              from the same zip); the model is HRE.from_pretrained(zip, env, ...): its policy and
#                              policy_kwargs are the zip's (HRE runs no Stage I)
#   alpha                      weight of the human-centred advantage
#   beta                       P(human-agent episode): goes into env_kwargs["beta"]; with beta < 1 the env needs
#                              env_kwargs filler (here a player of the partner's kind: it plays the human's seat by construction;
#                              filler: pretrained, the frozen pi_0, plays it badly on KAZ, docs/results.md) and
#                              appends the task-gate flag
#   human_learning_rate        V_H's: 1e-3, the human critic's measured better setting (docs/findings.md, as in rlhg.yml);
#                              the library's default too, written out so that each run's config.yml records it
# Same partner, env_kwargs, n_envs, n_timesteps and PPO hyperparameters as ppo.yml (PPO continued) and rlhg.yml; beta and
# its filler, RLHG's and HRE's partner embedding, are the one env difference from PPO (tests/zoo/test_configs.py).
# Paths are relative to the working directory; override with -params pretrained_agent:"'path/to/ppo.zip'".
# Train: python -m sb3_rlhg.train --algo hre --env rlhg/KAZ-v0 -conf zoo_configs/hre.yml -f logs --seed 1

rlhg/KAZ-v0:
  n_envs: 4
  n_timesteps: !!float 2e5
  policy: MlpPolicy
  pretrained_agent: logs/pretrain/ppo/rlhg-KAZ-v0_1/rlhg-KAZ-v0.zip
  alpha: 2.0
  beta: 0.8
  n_steps: 512
  batch_size: 256
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: !!float 3e-4
  human_learning_rate: !!float 1e-3
  env_kwargs:
    partner: expert
    filler: expert

rlhg/Tag-v0:
  n_envs: 4
  n_timesteps: !!float 2e5
  policy: MlpPolicy
  pretrained_agent: logs/pretrain/ppo/rlhg-Tag-v0_1/rlhg-Tag-v0.zip
  alpha: 2.0
  beta: 0.8
  n_steps: 512
  batch_size: 256
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: !!float 3e-4
  human_learning_rate: !!float 1e-3
  env_kwargs:
    partner: expert
    filler: expert

rlhg/Spread-v0:
  n_envs: 4
  n_timesteps: !!float 1e5
  policy: MlpPolicy
  pretrained_agent: logs/pretrain/ppo/rlhg-Spread-v0_1/rlhg-Spread-v0.zip
  alpha: 2.0
  beta: 0.8
  n_steps: 512
  batch_size: 256
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: !!float 3e-4
  human_learning_rate: !!float 1e-3
  env_kwargs:
    partner: expert
    filler: expert

# n_envs counts game copies (3 AI slots each)
rlhg/KAZTeam-v0:
  n_envs: 2
  n_timesteps: !!float 2e5
  policy: MlpPolicy
  pretrained_agent: logs/pretrain/ppo/rlhg-KAZTeam-v0_1/rlhg-KAZTeam-v0.zip
  alpha: 2.0
  beta: 0.8
  n_steps: 256
  batch_size: 256
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: !!float 3e-4
  human_learning_rate: !!float 1e-3
  env_kwargs:
    partner: expert
    filler: expert

# Overcooked: HRE from the PPO_BC agent.
rlhg/Overcooked-cramped_room-v0:
  n_envs: 4
  n_timesteps: !!float 3e5
  policy: MlpPolicy
  pretrained_agent: logs/pretrain/ppo/rlhg-Overcooked-cramped_room-v0_1/rlhg-Overcooked-cramped_room-v0.zip
  alpha: 2.0
  beta: 0.8
  n_steps: 400
  batch_size: 400
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: !!float 3e-4
  human_learning_rate: !!float 1e-3
  env_kwargs:
    # bc: the layout's committed BC clone of the train trials (sampling its actions); H_proxy is for evaluation only
    partner: bc
    reward_shaping: 1.0
    filler: bc

rlhg/Overcooked-coordination_ring-v0:
  n_envs: 4
  n_timesteps: !!float 3e5
  policy: MlpPolicy
  pretrained_agent: logs/pretrain/ppo/rlhg-Overcooked-coordination_ring-v0_1/rlhg-Overcooked-coordination_ring-v0.zip
  alpha: 2.0
  beta: 0.8
  n_steps: 400
  batch_size: 400
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: !!float 3e-4
  human_learning_rate: !!float 1e-3
  env_kwargs:
    # bc: the layout's committed BC clone of the train trials (sampling its actions); H_proxy is for evaluation only
    partner: bc
    reward_shaping: 1.0
    filler: bc

