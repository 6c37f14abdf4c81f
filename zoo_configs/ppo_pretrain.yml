# pi_0, the self-centred agent of the comparison: stock PPO on the task reward, rl-zoo3 schema. PPO continued (ppo.yml),
# RLHG (rlhg.yml) and HRE (hre.yml) all start from its zip (their pretrained_agent). Train it into its own log folder:
#   python -m sb3_rlhg.train --algo ppo --env rlhg/KAZ-v0 -conf zoo_configs/ppo_pretrain.yml -f logs/pretrain --seed 1
#   -> logs/pretrain/ppo/rlhg-KAZ-v0_1/rlhg-KAZ-v0.zip, the path the three configs name
# -f logs/pretrain, not logs: rl-zoo3 numbers the runs of one algorithm and env in one folder (logs/ppo/<env>_1, _2, ...),
# so pi_0 and PPO continued under logs/ppo/ would swap numbers with the order they ran in, and rl-zoo3's all_plots -f logs
# and plot_runs.py logs/ppo/<env>_* would average pretraining and continuation together.
# This is pretraining, not the comparison: its partner may differ from the comparison's where pi_0 needs it (Tag below);
# the partner in the human's seat is an env setting (env_kwargs), see wrappers.SingleAIEnv.

# with the expert archer beside it, pi_0 goes from 0.5 to 6.5 own kills per game in 150k steps
# (task return 37 -> 42) while the human's kills fall from 40 to 35: the conflict RLHG addresses.
rlhg/KAZ-v0:
  n_envs: 4
  n_timesteps: !!float 3e5
  policy: MlpPolicy
  n_steps: 512
  batch_size: 256
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: !!float 3e-4
  env_kwargs:
    partner: expert

# pi_0 learns to chase with a random partner: with the expert in the loop (15 tags of 100 steps on its own)
# the AI's share of the task reward is too small to learn from in 150k steps (AI tags stay ~1 per episode,
# also with gamma 0.95, lr 1e-3, 10 epochs, VecNormalize); with a random partner it reaches ~17 AI tags.
# PPO continued, RLHG and HRE then all continue it with the expert (ppo.yml, rlhg.yml, hre.yml).
rlhg/Tag-v0:
  n_envs: 4
  n_timesteps: !!float 2e5
  policy: MlpPolicy
  n_steps: 512
  batch_size: 256
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: !!float 3e-4
  env_kwargs:
    partner: random

rlhg/Spread-v0:
  n_envs: 4
  n_timesteps: !!float 2e5
  policy: MlpPolicy
  n_steps: 512
  batch_size: 256
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: !!float 3e-4
  env_kwargs:
    partner: expert

# KAZ with a human archer and three AI archers (one shared policy, a SuperSuit vec env):
# n_envs counts game copies; each has 3 AI slots, so a rollout is n_envs * 3 * n_steps steps.
rlhg/KAZTeam-v0:
  n_envs: 2
  n_timesteps: !!float 3e5
  policy: MlpPolicy
  n_steps: 256
  batch_size: 256
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: !!float 3e-4
  env_kwargs:
    partner: expert

# Overcooked with the partner cloned from the 2019 human trials (Carroll et al.), shaped reward on.
rlhg/Overcooked-cramped_room-v0:
  n_envs: 4
  n_timesteps: !!float 3e5
  policy: MlpPolicy
  # PPO_BC starts its actor from the BC clone of the train trials (from scratch: 0.46 soups after 250k steps)
  init_policy_from: wrappers/overcooked/models/cramped_room/bc.zip
  n_steps: 400
  batch_size: 400
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: !!float 3e-4
  env_kwargs:
    # bc: the layout's committed BC clone of the train trials (sampling its actions); H_proxy is for evaluation only
    partner: bc
    reward_shaping: 1.0

rlhg/Overcooked-coordination_ring-v0:
  n_envs: 4
  n_timesteps: !!float 3e5
  policy: MlpPolicy
  # PPO_BC starts its actor from the BC clone of the train trials (from scratch: 0.46 soups after 250k steps)
  init_policy_from: wrappers/overcooked/models/coordination_ring/bc.zip
  n_steps: 400
  batch_size: 400
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: !!float 3e-4
  env_kwargs:
    # bc: the layout's committed BC clone of the train trials (sampling its actions); H_proxy is for evaluation only
    partner: bc
    reward_shaping: 1.0

