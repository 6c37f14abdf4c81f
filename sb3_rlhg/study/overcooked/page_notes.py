"""The Overcooked benchmark page's prose: the differences from 2019 and what each measured (:data:`NOTES`), and how the
PPO agents were trained and why a PPO cell misses (:data:`PPO_NOTES`), dated where they give measured figures."""

NOTES = """
## The differences from 2019, and what each one measured

Read in human_aware_rl (master: `imitation/behavioural_cloning.py`, `experiments/bc_experiments.py`,
`human/process_dataframes.py`, the `data/` pickles and notebooks) and its overcooked_ai submodule (commit 6eaceb0).
Every figure below is a 100-games-per-seat measurement in the tables above (mean of the two seats, reward per
episode); "ours" is the committed clones (this project's recipe, seed 0).

1. **Unblocking when stuck** (2019: every BC agent; this project before: none). 2019's `ImitationAgentFromPolicy`
   keeps the (state, action) of its last `stuck_time + 1 = 4` decisions; once that history is full, if the
   player's position and orientation at the last 3 decisions and now are equal, the 3 actions taken there get
   probability 0 and the rest is renormalised before sampling. `ClonePartner(stuck_time=3)` does exactly this
   (pose read from the observation), on by default for the committed clones (`partner_stuck_time` of
   `OvercookedGame`, 0 turns it off). Measured (`no_unstuck` -> `as_2019`): cramped_room 54.4 -> 90.5,
   asymmetric_advantages 85.7 -> 131.3, coordination_ring 30.5 -> 56.2, random0 11.5 -> 22.9, random3 15.8 -> 35.3;
   the ratio to 2019 from 0.39-0.63 to 0.85-0.96. This is the difference that mattered most: without it two clones
   facing each other in a corridor stand there for the rest of the episode.
2. **The training recipe.** 2019 (`run_all_bc_experiments`, stable-baselines' `pretrain`): learning rate 1e-3,
   Adam epsilon 1e-8, minibatches of 64, a fixed 100 / 120 / 120 / 90 / 110 epochs (the five layouts in this
   page's order), the *final* weights kept, 15 % of the steps held out at random. Their `bc_metadata.pickle`
   files show the validation loss at its lowest in the first quarter of training and rising after (cramped_room
   BC seed 0: 0.728 -> 0.760): the 2019 clones are over-trained. Ours: learning rate 3e-3, epsilon 1e-5,
   minibatches of 256, early stopping on the validation loss (patience 15) keeping the best epoch, 20 % of the
   seat-episodes held out. `scripts/clone_overcooked_humans.py --recipe 2019` trains 2019's way (seed 0);
   its clones, unblocking (`recipe_2019`): 108.9 (1.02), 149.1 (1.09), 86.7 (1.34), 31.1 (1.21), 44.7 (1.09). The
   recipe matters, in both directions: it closes cramped_room's gap and overshoots coordination_ring and
   random0. Their held-out agreement (each on its own held-out episodes) is lower than ours on all ten clones (e.g.
   random0 BC 0.604 vs 0.653):
   over-training sharpens the distributions, so the clones hesitate less and cook more. With it 3 of 5 layouts
   are within 15 %, against 4 of 5 for ours, so the committed clones were **not** retrained.
3. **Which model of several seeds.** 2019 trained 5 seeds per clone and picked one BC and one H_proxy per layout
   by hand, "to more or less match in performance" and "non-best" ones (the comments in `bc_experiments.py`);
   their seeds' BC self-play spread (`bc_models_all_evaluations.pickle`): cramped_room 77.8-112.0,
   coordination_ring 67.4-87.2, random0 16.2-34.4. The seeds chosen in the code (`selected_models`) are not the
   ones `best_bc_model_paths.pickle` names (e.g. cramped_room train seed 0 vs 3), and the models are not
   published, so 2019's cell cannot be replayed. Ours, over training seeds (the table above; each seed its own
   BC and H_proxy): cramped_room 76.7-94.7, asymmetric_advantages 98.6-131.3, coordination_ring 42.2-69.8,
   random0 16.8-25.0, random3 33.5-38.8. The committed seed 0 is the best of four on asymmetric_advantages by
   21 reward; over seeds our recipe is 0.80-0.87 of 2019 on every layout (2 of 5 within 15 %), and 2019's recipe
   (item 2, seed 0 only) 1.02-1.34. The seed is as large a difference as any switch in this list, and 2019 chose
   theirs by looking at the results.
4. **2019's BC+H_proxy cell is one pair of models**: 100 games per seat with a standard error of 3-8 reward (not 5
   seeds); the ratio's CI carries that error. On random0 its two seats differ by 10.5 reward (20.5 / 31.0),
   more than our seat0/seat1 difference.
5. **The features** (partly switchable). 2019's `featurize_state` (overcooked_ai 6eaceb0) is 64 numbers (30 per player): the
   closest onion, dish and soup *including those on counters*, the closest empty / one-onion / two-onion /
   cooking / ready pot, a facing-an-empty-counter bit, walls, the other player's offset and an absolute position (player 1's is
   player 0's position: `abs_pos_p1 = np.array(p0.position)` in that code).
   Ours is overcooked-ai 1.1.0's 96 numbers, with objects on counters not seen (`counter_goals=False`). The 2019
   set is not reimplemented here; the part that can be switched, seeing objects on counters (clones trained with
   `--counter-goals`, our recipe, unblocking; `counters`), made things worse where measured: cramped_room 63.3
   (0.59, against 0.85) and random0 18.4 (0.72, against 0.89).
6. **random3's start cells.** The env starts random3 where the human trials start (player 0 at (6, 3), player 1 at
   (1, 3)); 2019's `random3.layout` starts them at (3, 3) and (3, 1) (the other four layouts start alike).
   From 2019's cells (`start_2019`, the committed clones): 32.4 (0.79) against 35.3 (0.86): no gain.
7. **The same in both** (checked, nothing to measure): the dynamics (a pot starts cooking when its third onion
   goes in, 20 steps, 20 a soup: 2019's `step_environment_effects` and this env, which replays all 76 trials
   exactly); the data (the training set sizes in 2019's `bc_metadata.pickle`, in batches of 64, match our clones'
   step counts to within one batch on all ten clones: the same trials, both seats, whole rounds); the network
   (64-64 tanh MLP, the categorical head); the play (sampled, both seats, 100 games of 400 steps each, from the
   layout's start state).

**cramped_room**, the one layout outside 15 % with the committed clones (0.85, CI [0.80, 0.90]): seed 1 of the
same recipe gives 94.7 (0.89, within), seed 2 76.7 (0.72); 2019's recipe gives 108.9 (1.02) but overshoots two
other layouts by more. No switch found here closes every layout at once: over seeds, our recipe sits about 15 %
below 2019's hand-picked pairs and 2019's recipe above them.

**human+human.** With 2019's filter (a round's first 400 game loops, rounds reaching a third of
`min_hh_rew_per_scenario`), the package's trials give 2019's figure exactly on four layouts. On cramped_room
they give 97.3 (15 rounds) against 97.5: 2019 filtered all rounds, the package ships only those that passed the
filter on the whole round, and one more round of 100 (five soups) gives exactly 97.5. Without the filter (every
round of the package) the figures are 3-16 % lower.

**Before this page**, the clones' `report.json` (10 episodes, BC as player 0, no unblocking) gave ratios 0.41 /
0.67 / 0.55 / 0.15 / 0.49; the same clones over 100 games per seat without unblocking give 0.51 / 0.63 / 0.47 /
0.45 / 0.39 (`no_unstuck`): ten games of one seat were too few, on random0 most of all.
"""

PPO_NOTES = """
## How the PPO agents were trained, against 2019

Read in human_aware_rl (master: `ppo/ppo.py`'s defaults, `experiments/ppo_{bc,sp,hm}_experiments.sh` and `.py`).

1. **Seats: as 2019.** One agent plays both seats: each episode the seats swap cooks with probability 1/2
   (`random_seats`, as overcooked-ai's gym env drew `agent_idx`). PPO_SP's two seats are both the learner (our
   SuperSuit path, `wrappers.vec.make_vec_env`: each game step gives a sample per seat, so its 3M samples are 1.5M
   game steps; 2019 trained on one seat's samples).
2. **Observations: not as 2019.** 2019's PPO saw the lossless 26-layer masks through 3 convolutions of 25 filters
   and 3 hidden layers of 64 (`NETWORK_TYPE="conv_and_mlp"`). Ours see the 96 features through SB3's 64-64 MLP,
   the clones' observation, so that PPO_BC can start from the BC clone; those features do not see objects on
   counters (`counter_goals=False`). On random0 (forced_coordination) every onion and dish goes to the other cook
   over a counter. PPO_SP with 2019's network (`settings_2019_conv`) is measured on every layout, seed 0 ("Where a
   PPO cell misses" below).
3. **Start: from the BC clone** (PPO_BC and PPO_Hp; 2019 trained from scratch). PPO_SP starts from scratch.
4. **Steps: far fewer.** Ours: PPO_BC and PPO_Hp 600k samples per run (seed 0 of PPO_BC continued on some
   layouts: the pi_0 table), PPO_SP 3M samples (at 600k its self-play curve still climbed on every layout). 2019's
   PPO_BC: 8e6 (cramped_room), 1e7 (asymmetric_advantages), 1.6e7 (coordination_ring), 9e6 (random0), 1.2e7
   (random3); PPO_SP: 6e6, 7e6, 1e7, 7.5e6, 8e6. The training curves above show where each run stood.
5. **Hyperparameters.** 2019: learning rate 1e-3 (PPO_BC: 1.5e-3 on random0 and random3, annealed linearly to
   1/1.5-1/3 of it by the run's end, `LR_ANNEALING` 1.5-3; PPO_SP: 6e-4 on coordination_ring, 8e-4 on random0 and
   random3, constant, `LR_ANNEALING` left at 1), value coefficient 0.1-1; 12,000 samples per update (30 envs of 400
   steps), 8 epochs of 6-15 minibatches; entropy 0.1; clip 0.05; gradient norm 0.1;
   lambda 0.98; the shaped reward annealed to 0 over 1e6-6e6 steps; and PPO_BC's partner annealed from the agent
   itself to BC over `SELF_PLAY_HORIZON` (e.g. 5e5-3e6 steps on cramped_room; none on random0). Ours
   (`zoo_configs/overcooked/ppo.yml`): learning rate 3e-4, constant; 3,200 samples per update (8 envs of 400 steps),
   4 epochs of 800; entropy 0.01; clip 0.2; gradient norm 0.5; lambda 0.95; the shaped reward kept at weight 1; BC
   throughout.
6. **Which checkpoint.** 2019 scored the best checkpoint of each run, by the team's sparse reward in training
   (`best=True` in `run_all_ppo_{bc,sp}_experiments`); ours is the final one. PPO_SP runs keep 2019's best
   checkpoint too, and `settings_2019_best` scores it ("Where a PPO cell misses" below).
7. **The same:** the scoring (100 games per seat with H_proxy, both sampling, H_proxy unblocking when stuck, 400
   steps), the dynamics, the clones' training data.

## Where a PPO cell misses, measured (2026-12-22)

- **PPO_BC on random0** (0.61 at 600k steps over 3 seeds): its curves still rose at 600k (last quarter +4.6 %,
  +19.9 %, +31.6 % on the quarter before, seeds 0-2). Seed 0 continued (`--extend`, the pi_0 table): with H_proxy
  57.2 at 1.2M steps, 71.2 (1.05x of 2019's 67.9) at 2.4M, 79.4 (1.17x) at 4.8M, where it plateaued (+1.5 %).
  The miss is the steps: 2019 trained 9e6. On the other four layouts PPO_BC is 1.09-1.95x of 2019's, not
  investigated.
- **PPO_SP** (3 seeds at 3M samples; 2 of 5 within 20 %: asymmetric_advantages 0.93, random0 0.88; out:
  cramped_room 0.46, coordination_ring 0.70, random3 0.05). It is not the task skill: with itself (the SP+SP table)
  it makes 1.10x, 2.86x, 1.30x and 1.60x of 2019's SP+SP on the first four layouts. What misses is its play with
  H_proxy:
  - Longer self-play lowered it. The 600k runs (`--methods ppo_sp --seeds 0 --steps 600000 --train-out
    runs/overcooked_benchmark_sp600k`), seed 0, 600k / 3M samples: cramped_room 89.8 / 66.4, asymmetric_advantages
    69.5 / 59.8, coordination_ring 31.0 / 40.0, random0 19.0 / 29.2, random3 1.4 / 1.0; on cramped_room self-play's
    own soups rose meanwhile (6.5 a game at 600k, 11.0 from 0.9M on): its conventions drift from the human's.
  - 2019's two SP settings that the recipe lacks, entropy 0.1 (ours 0.01) and the shaped reward annealed to 0
    (over 2019's fraction of its run: the `settings_2019` variant, taken from 2019's `ppo/ppo.py` and
    `ppo_sp_experiments.sh`, not tuned here), seeds 0-1 (the variants table): cramped_room 140.4 (1.35x; the
    recipe 47.3), asymmetric_advantages 73.1 (1.04x; 65.1), coordination_ring 60.8 (0.87x; 49.0), random0 11.2
    (0.37x; 27.0), random3 5.2 (0.17x; 1.5). On cramped_room and coordination_ring they are most of the miss (+93
    and +12 reward; cramped_room then overshoots 2019 by 35 %). On random0 they lose: annealed within the first
    third of our 3M samples (2019: 2.5M of 7.5M game steps, 5-10x our run), self-play there collapsed to 7.5 reward
    with itself. These runs' self-play curves still rose at 3M (coordination_ring +33 % and +23 % in the last
    quarter), so they are not plateaued. With these settings 2 of 5 layouts are within 20 % as well (asymmetric_advantages,
    coordination_ring).
  - random3: self-play never delivered a soup in 3M samples, on any of the 5 runs (its curve and SP+SP are 0). In
    one game of seed 0 with itself it potted 6 onions and never picked up a dish: it stopped at the shaped
    reward's first step. 2019 trained 8e6 game steps with a conv net on the lossless masks (items 2 and 4). The steps
    are measured (2026-12-22): `settings_2019` for 2019's 8e6 game steps (16M samples, the shaping annealed over
    2019's 2.5e6), seed 0 (`--methods ppo_sp --seeds 0 --layout random3 --steps 16000000 --train-variant
    settings_2019 --train-out runs/overcooked_benchmark_sp_2019_steps`; 7,526 s on one shared core). Self-play
    delivered its first soups at about 2.1M samples and plateaued from 4M on (8.2 soups a game, last quarter +1.9 %
    on the one before). With itself it makes 167.0 (1.37x 2019's SP+SP); with H_proxy 24.2 / 24.8, mean 24.5, 0.78x
    2019's 31.5: just outside 20 %, where the 3M runs made 0.05x and 0.17x. One seed, so no CI over training seeds.
    On random3 the miss is mostly the steps; the conv net (below) lands 0.93x over three seeds at its best checkpoint
    (seed 0 alone 1.21x), 0.91x at the final models.
  - `settings_2019` at 2019's steps on all five layouts (2026-12-24), seed 0, and seed 1 on cramped_room and
    asymmetric_advantages: the same command with each layout's
    2019 PPO_SP game steps as samples ×2 (`--layout <layout> --steps <2 × 2019's> --train-variant settings_2019
    --train-out runs/overcooked_benchmark_sp_2019_steps`), then scored by the same command with `--variant as_2019
    --merge results/overcooked_benchmark.json --out runs/sp_2019_steps.json --page runs/sp_2019_steps.md` (its PPO
    cells: `results/overcooked_benchmark_sp_2019_steps.json`). Two runs at a time, one torch thread each, load average 2.0,
    on a faster machine than the 3M runs' (AMD EPYC with AVX-512: 10-11k samples/s a run). Every self-play curve
    plateaued (last quarter -0.3 % to +2.2 % on the one before). Mean of seats with H_proxy, ratio to 2019 (95 % CI:
    seeds, then games, and 2019's seeds; with one training seed, games only), self-play with itself, training time:

    | layout | seeds | samples | H_proxy: seat0/seat1 | mean of seats | ratio | within 20 % | SP+SP (ratio) | train s a run |
    |---|---|---|---|---|---|---|---|---|
    | cramped_room | 2 | 12M | 135.2/134.1 | 134.7 [125.9, 142.9] | 1.29 [1.17, 1.43] | above | 258.9 (1.30) | 1,098-1,099 |
    | asymmetric_advantages | 2 | 14M | 34.8/106.3 | 70.6 [60.2, 81.1] | 1.00 [0.73, 1.49] | yes | 479.9 (2.87) | 1,356-1,370 |
    | coordination_ring | 1 | 20M | 55.0/58.0 | 56.5 [53.2, 59.8] | 0.81 [0.65, 1.05] | yes | 220.0 (1.15) | 1,852 |
    | random0 | 1 | 15M | 39.0/41.2 | 40.1 [36.0, 44.4] | 1.31 [0.98, 1.93] | above | 319.8 (2.11) | 1,410 |
    | random3 | 1 | 16M | 24.2/24.8 | 24.5 [22.3, 26.7] | 0.78 [0.67, 0.91] | below | 167.0 (1.37) | 1,553 |

    Seed 1 against seed 0, mean of seats: cramped_room 141.0 / 128.3, asymmetric_advantages 76.9 / 64.2.

    2019's steps change which layouts miss, not how many: 2 of 5 within 20 % (asymmetric_advantages,
    coordination_ring), as with the recipe at 3M (asymmetric_advantages, random0). cramped_room and random0
    now lie above 2019's (by 29 % and 31 %; random0's CI, from 2019's five seeds, reaches 0.98), where the 3M
    settings_2019 runs lay at 1.35x and 0.37x: on random0 the shaping annealed over 2019's 2.5M game steps no longer
    collapses self-play (2.11x 2019's SP+SP). coordination_ring gains nothing from the steps (0.87x at 3M over two
    seeds, 0.81x here). random3's run came out exactly as on 2026-12-22 (24.2 / 24.8, SP+SP 167.0) on the other
    machine, in 1,553 s against 7,526 s. What stayed different from 2019 is the network (MLP on 96 features, not the
    conv net on the lossless masks) and the checkpoint (final, not the best by the training reward): both are
    measured in the next item.
  - **2019's checkpoint and 2019's network** (2026-12-24). 2019 scored each PPO_SP run's best checkpoint
    (`best=True`): their baselines fork (micahcarroll/baselines, `ppo2/ppo2.py`) saved the model after an update
    whenever the team's mean sparse reward over the last 100 training games beat every earlier value and 50
    (`SAVE_BEST_THRESH`). Self-play training now keeps that checkpoint beside the final model (`best_model.zip`,
    `sb3_rlhg/study/overcooked/self_play.py`); the variant `settings_2019_best` scores it. Keeping it changes no bit
    of training: the final models of these runs are bit for bit those of the `settings_2019` runs above (checked on
    every layout). `settings_2019_conv` also swaps the network for 2019's (`network.Conv2019`: a 5x5 and two 3x3
    convolutions of 25 filters, three dense layers of 64, leaky ReLU 0.2, on the lossless masks; H_proxy keeps
    seeing its features), and is scored from its best checkpoint too. The same commands as the item above with
    `--train-variant settings_2019_best` (or `settings_2019_conv`), scored into `runs/sp_2019_best.json`; cells in
    `results/overcooked_benchmark_sp_2019_steps.json`. Seed 0 of every layout and seed 1 of
    asymmetric_advantages and cramped_room; the conv net, seed 0 on every layout and seeds 1 and 2 on cramped_room,
    random0 and random3; two or three runs at a time, one torch thread each, load average 2-3.

    | layout | agent | best at (samples, per seed) | seat0/seat1 | mean of seats | ratio | within 20 % | final's | SP+SP |
    |---|---|---|---|---|---|---|---|---|
    | cramped_room | MLP | 9.2M, 7.7M | 141.6/145.2 | 143.4 [136.6, 149.5] | 1.38 [1.26, 1.51] | above | 1.29 | 1.29 |
    | cramped_room | conv | 6.9M, 10.0M, 10.0M | 102.4/100.3 | 101.3 [86.7, 113.4] | 0.97 [0.83, 1.12] | yes | 1.01 | 1.21 |
    | asymmetric_advantages | MLP | 1.5M, 2.8M | 29.5/107.8 | 68.7 [60.4, 77.6] | 0.98 [0.72, 1.45] | yes | 1.00 | 2.87 |
    | asymmetric_advantages | conv | 13.6M | 45.2/115.4 | 80.3 [71.0, 89.9] | 1.14 [0.85, 1.69] | yes | 1.08 | 2.83 |
    | coordination_ring | MLP | 3.9M | 78.4/74.6 | 76.5 [73.2, 79.9] | 1.10 [0.89, 1.42] | yes | 0.81 | 1.14 |
    | coordination_ring | conv | 12.9M | 38.6/40.6 | 39.6 [37.1, 42.2] | 0.57 [0.46, 0.74] | below | 0.53 | 1.05 |
    | random0 | MLP | 13.4M | 43.2/34.8 | 39.0 [34.8, 43.4] | 1.28 [0.95, 1.88] | above | 1.31 | 2.09 |
    | random0 | conv | 11.5M, 14.5M, 10.2M | 6.7/47.7 | 27.2 [20.8, 32.4] | 0.89 [0.61, 1.34] | yes | 1.16 | 1.31 |
    | random3 | MLP | 14.6M | 20.8/25.0 | 22.9 [20.4, 25.4] | 0.73 [0.62, 0.85] | below | 0.78 | 1.34 |
    | random3 | conv | 12.4M, 13.3M, 14.0M | 32.3/26.3 | 29.3 [18.2, 37.8] | 0.93 [0.59, 1.24] | yes | 0.91 | 1.48 |

    Ratios to 2019's cells (95 % CI: seeds, then games, and 2019's seeds). "final's" is the ratio of the same
    run's last model on the same games (the cells `..._final+h_proxy`; for the MLP they are the `settings_2019`
    cells above, game for game); "SP+SP" is the scored agent with itself against 2019's SP+SP.

    What the checkpoint did. Where self-play's reward saturates (24 soups a game on asymmetric_advantages, 11 on
    coordination_ring, both from early on), the rule keeps the first update at that maximum: 1.5M-3.9M samples of
    runs of 14M-20M. On coordination_ring that early agent fits H_proxy better (76.5 against the final model's
    56.5); on asymmetric_advantages the two seeds move in opposite directions (73.0 / 64.3 against 64.2 / 76.9).
    On the other layouts self-play still crept up late, the best update came at 7.7M-14.6M, and its score is the
    final's within the games' noise (random0 39.0 / 40.1, random3 22.9 / 24.5, cramped_room 143.4 / 134.7 over two
    seeds). With 2019's checkpoint and our network the count stays at 2 of 5 within 20 % (asymmetric_advantages,
    coordination_ring); cramped_room and random0 stay above 2019's, random3 below.

    What the network did (seed 0; 2026-12-24). On cramped_room the conv net plays with itself nearly as well as the
    MLP (241.8 against 258.2, both over 2019's 198.8) but fits H_proxy less well: 107.9 at its final model and 86.0
    at its best checkpoint (6.9M), against the same seed's MLP at 128.3 and 138.9; both within 20 % of 2019's 104.0.
    On random0 and random3 the conv net's two checkpoints fall on opposite sides of 2019's cell: random0 0.67 (best,
    11.5M) and 1.33 (final), random3 1.21 (best, 12.4M) and 0.86 (final), while self-play's own curve stays flat
    (about 9-10 soups a game from 2M samples on random0 and 4M on random3, both plateaued). One run's score with
    H_proxy moves by 0.2-0.7x of 2019's cell between two checkpoints 3.5M samples apart whose self-play is the
    same: with one training seed, within or outside 20 % is decided by which checkpoint is scored. On
    asymmetric_advantages both checkpoints are within 20 % (1.14 at 13.6M, 1.08 final); with itself the best one
    makes 23.6 soups a game (2.83x 2019's SP+SP, the MLP's 2.87x). On coordination_ring the conv net's best
    checkpoint (12.9M) makes 10 soups in each of 100 games with itself (200.0, 1.05x 2019's SP+SP; its evaluations
    of 16 games averaged 5.6-10.0 from 2M samples on) and plays badly with H_proxy at both checkpoints (0.57
    and 0.53; the MLP's were 1.10 and 0.81): near the lowest of 2019's five seeds there (40.8). Over the five
    layouts, the conv net with 2019's checkpoint is within 20 % on 2 of 5 (cramped_room, asymmetric_advantages), with
    its final model on 3 of 5 (and random3); the MLP with the best checkpoint also on 2 of 5. Training cost: 4,111 s
    (cramped_room, 12M samples, beside two MLP runs), 5,382 s (random0, 15M), 7,289 s (random3, 16M), 7,928 s
    (asymmetric_advantages, 14M) and 8,226 s (coordination_ring, 20M), the last four beside one other conv run
    (2.2k-2.8k samples/s; asymmetric_advantages and coordination_ring were stopped and resumed from their resume
    files, 1.5M and 7.5M samples in, and ran beside a third process for part of the time).

    2019's own seeds are as far apart. Their five PPO_SP seeds with H_proxy (mean of seats, `reference.py`): one
    seed lies within 20 % of the mean of the other four on 5, 4, 2, 3 and 3 of 5 seeds (cramped_room,
    asymmetric_advantages, coordination_ring, random0, random3; coordination_ring's seeds run from 40.8 to 111.0,
    random0's from 12.2 to 47.2). Taking those as each layout's chance, one more 2019 seed per layout would be
    within 20 % on 4 of 5 layouts with probability 0.47; a mean of three of their seeds is within 20 % of their
    five-seed mean in 10, 10, 8, 8 and 10 of the 10 triples (probability about 0.96 of 4 of 5). The target can be
    judged on three seeds a layout, not on one: one seed of 2019's full protocol misses it about half the time.

    Three seeds of the conv net on cramped_room, random0 and random3 (2026-12-24; cramped_room's seeds 1 and 2
    resumed once from their resume files; scored with `--seeds 0 1 2`, collect only). cramped_room: best checkpoints at 6.9M,
    10.0M and 10.0M samples score 86.0, 103.9 and 114.1 with H_proxy (mean of seats), 101.3 [86.7, 113.4] over the
    three, 0.97 [0.83, 1.12] of 2019's 104.0; their final models 107.9, 102.6 and 104.4 (1.01). With itself each
    makes 238-242 (1.21x 2019's SP+SP). random0: best checkpoints at 11.5M, 14.5M and 10.2M score 20.5, 30.4 and
    30.7, 27.2 [20.8, 32.4] over the three, 0.89 [0.61, 1.34] of 2019's 30.6; their final models 40.5, 29.5 and
    36.5 (1.16); with itself 198-200 (1.31x). Both seats as 2019's: the cook on the left (seat 0) of random0 makes
    4.6-8.8 with H_proxy (2019: 23.2), the one on the right 34.4-56.8 (2019: 37.9). On both layouts seed 0 was the
    lowest of the three (by 0.14 and 0.22 of 2019's cell): one seed understated the conv net, and both layouts are
    within 20 % over three seeds, at the best checkpoint and at the final model. Seed 1 of random0 had not plateaued
    (last quarter +3.3 %; seeds 0 and 2 -0.9 % and -1.5 %). Training: cramped_room 3,672 s and 3,735 s a run (12M
    samples; each includes about 18 minutes of being paused, so about 2,600-2,650 s of training), random0 3,953 s
    and 4,509 s (15M), two at a time, one torch thread each, load average 2.0-2.4. random3 (seeds 1 and 2 stopped and
    resumed from their resume files twice): best checkpoints at 12.4M, 13.3M and 14.0M samples score 38.1,
    17.9 and 31.9 with H_proxy, 29.3 [18.2, 37.8] over the three, 0.93 [0.59, 1.24] of 2019's 31.5; their final
    models 27.0, 28.9 and 30.1 (0.91 [0.79, 1.05]); with itself 180-182 (1.48x). Here seed 0 was the highest of
    the three, and seed 1's best checkpoint the lowest (17.9, its seat 1 11.2) while its final model, 2.7M samples
    later with the same self-play (8.5 soups a game in both quarters), made 28.9: on random3 as on random0 the
    checkpoint 2019's rule picks moves one seed's score by more than the seeds differ at their final models
    (27.0-30.1). All three plateaued (last quarter +1.7 %, +0.5 %, +1.1 %). Training 7,289 s, 7,929 s and 7,631 s
    a run (16M samples); seeds 1 and 2 include up to 19 minutes of being paused and, up to 17:52 UTC, the old
    one-game-at-a-time evaluation (below).

    Under way: seeds 1 and 2 of the conv net on asymmetric_advantages and coordination_ring (`--seeds 1 2`, two
    runs at a time; `--list` says how far a stopped one got). From 2026-12-24 17:40 UTC the runs that start or
    resume play self-play's periodic evaluation (16 games every 100k samples) all at once, one forward pass a step
    for every game and seat (`pairings.play_self_play_games`: the same seeds and draws as one game at a time,
    checked action for action in the tests and game for game on the committed SP+SP cells of random0's conv run and
    coordination_ring's MLP run); that evaluation took about a fifth of a conv run's time (py-spy on a random3 run),
    so those runs' `seconds` are not comparable with the runs before. With three seeds where they have finished and
    seed 0 elsewhere, the conv net's best checkpoint is within 20 % on 4 of 5 (cramped_room, random0 and random3
    over three seeds, asymmetric_advantages on seed 0); coordination_ring (seed 0: 0.57) is out. Defined and not yet
    run: `settings_2019_ppo`, the conv net and best checkpoint
    with 2019's self-play PPO hyperparameters (item 5: 12,000 game steps an update, 8 epochs, minibatches of 2,000
    game steps, each layout's learning rate and value coefficient, lambda 0.98, clip 0.05, gradient norm 0.1), the
    one part of 2019's protocol these variants still leave out.
  - Which PPO_SP the table shows, decided on 2026-12-24 before seeds 1 and 2 of random3, asymmetric_advantages and
    coordination_ring had finished (seed 0 of every layout and three seeds of two had been scored): once every layout
    has three seeds, the table's PPO_SP becomes `settings_2019_conv` at its best checkpoint on all five layouts,
    whatever it scores there, because of the variants run it leaves out the least of 2019's protocol (network and
    observation, checkpoint, entropy bonus, shaping, steps); the recipe's MLP cells move beside the other variants.
    Should `settings_2019_ppo` later have three seeds on every layout, it replaces it by the same rule. Never a
    choice per layout by the H_proxy score, which would tune on the partner that scores it. Until then the table
    keeps the recipe (the MLP, 3M samples).
"""
