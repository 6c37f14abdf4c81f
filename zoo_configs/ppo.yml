# PPO continued: stock PPO from pi_0 (ppo_pretrain.yml), on the comparison's partner and env settings, for the steps
# that RLHG and HRE fine-tune (rlhg.yml, hre.yml): the baseline they are compared with, on the same footing. rl-zoo3 schema.
#   pretrained_agent  pi_0's zip (ppo_pretrain.yml's run with -f logs/pretrain), the zip RLHG and HRE are built from.
#                     PPO continues it as -i/--trained-agent does (PPO.load(zip, env, **these hyperparameters), and
#                     the VecNormalize stats of its run if any); policy is pi_0's. Another zip:
#                     -params pretrained_agent:"'path/to/ppo.zip'" (as for rlhg/hre).
# Each entry holds rlhg.yml's and hre.yml's keys and values (partner, env_kwargs, n_envs, n_timesteps, the PPO
# hyperparameters) minus the method's own: alpha, the human critic, and beta with its filler. beta < 1 (agent-only
# episodes, the filler in the human's seat, the task-gate flag in the observation) is the partner embedding of RLHG and
# HRE; PPO has none, so every PPO episode is a human-agent one, with the same partner (tests/zoo/test_configs.py).
# RLHG's Stage I (V_phi, policy frozen) comes on top of n_timesteps.
# Train: python -m sb3_rlhg.train --algo ppo --env rlhg/KAZ-v0 -conf zoo_configs/ppo.yml -f logs --seed 1

rlhg/KAZ-v0:
  n_envs: 4
  n_timesteps: !!float 2e5
  policy: MlpPolicy
  pretrained_agent: logs/pretrain/ppo/rlhg-KAZ-v0_1/rlhg-KAZ-v0.zip
  n_steps: 512
  batch_size: 256
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: !!float 3e-4
  env_kwargs:
    partner: expert

# pi_0 was pretrained with a random partner (ppo_pretrain.yml); the comparison is with the expert, as RLHG's and HRE's.
rlhg/Tag-v0:
  n_envs: 4
  n_timesteps: !!float 2e5
  policy: MlpPolicy
  pretrained_agent: logs/pretrain/ppo/rlhg-Tag-v0_1/rlhg-Tag-v0.zip
  n_steps: 512
  batch_size: 256
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: !!float 3e-4
  env_kwargs:
    partner: expert

rlhg/Spread-v0:
  n_envs: 4
  n_timesteps: !!float 1e5
  policy: MlpPolicy
  pretrained_agent: logs/pretrain/ppo/rlhg-Spread-v0_1/rlhg-Spread-v0.zip
  n_steps: 512
  batch_size: 256
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: !!float 3e-4
  env_kwargs:
    partner: expert

# n_envs counts game copies (3 AI slots each)
rlhg/KAZTeam-v0:
  n_envs: 2
  n_timesteps: !!float 2e5
  policy: MlpPolicy
  pretrained_agent: logs/pretrain/ppo/rlhg-KAZTeam-v0_1/rlhg-KAZTeam-v0.zip
  n_steps: 256
  batch_size: 256
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: !!float 3e-4
  env_kwargs:
    partner: expert

# Overcooked: PPO_BC continued (pi_0's actor started from the BC clone, ppo_pretrain.yml's init_policy_from).
rlhg/Overcooked-cramped_room-v0:
  n_envs: 4
  n_timesteps: !!float 3e5
  policy: MlpPolicy
  pretrained_agent: logs/pretrain/ppo/rlhg-Overcooked-cramped_room-v0_1/rlhg-Overcooked-cramped_room-v0.zip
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
  pretrained_agent: logs/pretrain/ppo/rlhg-Overcooked-coordination_ring-v0_1/rlhg-Overcooked-coordination_ring-v0.zip
  n_steps: 400
  batch_size: 400
  n_epochs: 4
  ent_coef: 0.01
  learning_rate: !!float 3e-4
  env_kwargs:
    # bc: the layout's committed BC clone of the train trials (sampling its actions); H_proxy is for evaluation only
    partner: bc
    reward_shaping: 1.0
