# Mackey-Glass (Jang 1993, example 4): FLM whose structure the search finds.
# Run from the repository root (data paths resolve against the current directory):
#   python -m train configs/mackey_glass_flm.yaml
# The search runs with its defaults (structure.score: auto): on these 500 rows that is
# cross-validation over contiguous blocks of the .trn file only (10 blocks and a second
# partition shifted by half a block, gap rows from the autocorrelation, the ridge chosen by
# held-out score), and the chosen structure is then fitted on all .trn rows; the .chk file is the
# test set, reported and never used for any choice. bench/structure_search.py measures the
# options one at a time.
name: mackey_glass_flm
seed: 0
model:
  kind: flm
data:
  train: ../shared/data/mackey-glass/jang-example4-data.trn
  test: ../shared/data/mackey-glass/jang-example4-data.chk
  columns: [x_tm18, x_tm12, x_tm6, x_t, x_tp6]
  inputs: [x_tm18, x_tm12, x_tm6, x_t]
  target: x_tp6
  split: blocks
  val_fraction: 0.2
  n_blocks: 5
structure:
  enabled: true
fit:
  method: lstsq
output:
  runs_dir: runs
