# dcte-pretrain: the joint resolver that stage 3 tries before it trains (dcte_sb3.pretrain).
#   dcte-pretrain                                  # this config, into runs/pretrain/<time>/resolver.zip
#   dcte-pretrain windows=500 dagger_rounds=0 settings.gradient_steps=200   # a quick look
#   dcte-pretrain output=dcte_sb3/pretrained/resolver.zip                   # rebuild the shipped one
# The fields are dcte_sb3.pretrain.training.ResolverTraining's; the evidence for each value is
# in benchmarks/notes/ (the pretrained resolver's notes).
seed: 0                # draws the windows, the minibatches and the initial weights
windows: 10000         # training windows: pair conflicts on generated maps, with the search's plan
eval_windows: 300      # fresh windows (other maps) measured after each round
dagger_rounds: 5       # rounds that add the search's plans from where the resolver's rollouts went
learning_rate: 0.001   # Adam's, for the DQfD steps
gamma: 0.9             # the TD loss's discount, stage 3's DQN's
masked_rollouts: true  # roll out as stage 3 does (among the joint actions safe one step ahead) in DAgger
teacher: lowest_cost   # the search's plans it learns: fewest_steps (joint steps) or lowest_cost (sum of costs)
network:
  size: 11             # the canvas's side: the largest window the resolver plans in
  channels: [16, 32, 32]  # the 3 x 3 convolutions' output channels
  net_arch: [256]      # the Q-head's hidden layers
families:              # the generated maps the windows come from (never a benchmark's map)
  sizes: [16, 20, 24, 32]    # the maps' sides
  densities: [0.1, 0.3]      # random maps' obstacle probabilities (drawn in this range)
  rooms: [3, 4, 5]           # room maps' room sides
  corridors: [1, 2]          # maze maps' corridor widths
  robots: [8, 32]            # robots per map (drawn in this range), each on a shortest path
settings:              # the DQfD steps of each round
  gradient_steps: 4000       # per round
  batch_size: 256            # transitions per gradient step
  margin: 0.8                # the large-margin loss's margin (DQfD's)
  td_weight: 1.0             # the 1-step TD loss's weight beside it
  target_update_interval: 500  # gradient steps between target-network copies
threads: 2             # torch threads (the same count, the same weights)
progress_bar: true     # a tqdm bar over the windows drawn and the gradient steps
log_interval: 100      # gradient steps between the losses in TensorBoard and progress.csv
output: null           # where the artefact goes besides the run directory (e.g. the package's)

hydra:
  job:
    chdir: false
  run:
    dir: runs/pretrain/${now:%Y-%m-%d_%H-%M-%S}_seed${seed}
