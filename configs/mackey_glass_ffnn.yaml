# Mackey-Glass (Jang 1993, example 4): feed-forward neural net fitted on the MSE (Eq. 7) by
# variable-projection L-BFGS (fit.method: varpro, the FFNN's default) with early stopping on
# held-out blocks of the .trn file; the .chk file is the test set. Measured: test RMSE 0.0026 in
# about 280 iterations, 0.3 s of fit (fit.method: lbfgs, torch's L-BFGS on every weight: 0.0048).
#   python -m train configs/mackey_glass_ffnn.yaml
name: mackey_glass_ffnn
seed: 0
model:
  kind: ffnn
  hidden: [16, 16]
  activation: tanh
  dtype: float64
data:
  train: ../shared/data/mackey-glass/jang-example4-data.trn
  test: ../shared/data/mackey-glass/jang-example4-data.chk
  columns: [x_tm18, x_tm12, x_tm6, x_t, x_tp6]
  inputs: [x_tm18, x_tm12, x_tm6, x_t]
  target: x_tp6
  split: blocks
  val_fraction: 0.2
  n_blocks: 5
fit:
  method: varpro
  iterations: 500
  lr: 1.0
  patience: 50
  checkpoint_every: 100
output:
  runs_dir: runs
