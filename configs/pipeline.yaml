# The pipeline config of `python -m neurofuzzy analyse FDR` (and `pipeline`): one section per stage.
# Every key below is written out at its default value; a config of your own needs only the keys it
# changes (`analyse FDR --config mine.yaml`, or one value with `--set compat.gate_sigma=4`). Unknown
# keys and wrong types are errors naming the key path, before any stage runs. A run folder's
# config.yaml is this file resolved for that run: `analyse FDR --config RUN/config.yaml` reproduces it.
# Schema: neurofuzzy/pipeline/config.py.

# --- reading the FDR file: what the file itself cannot say (units in the key names) -------------
record:
  mapping: null                  # built-in mapping (configs/fdr/<name>.yaml) or a YAML path; null: the project's own layout
  aircraft: null                 # aircraft config (configs/aircraft/<name>.yaml) or a YAML path; null: the JSBSim 737
  runway_heading_deg: null       # true heading of the landing runway; null: the mapping's or the file's, else the mean track
  field_elevation_ft: null       # runway elevation above MSL; gives the height when no pressure altitude is recorded
  magnetic_variation_deg: null   # east positive; turns a magnetic heading channel into true heading
  touchdown_time_s: null         # in the file's time base; null: the mapping's or the file's (Table 2 needs one)
  allow_aircraft_mismatch: false # process a record whose mapping names another type than the aircraft config

# --- compatibility check: EKF + RTS smoother (neurofuzzy.flight.compat.CompatOptions; SI, rad) ---
compat:
  multirate: true                # each channel updates at its own samples; false: all PCHIP-resampled first (the paper's way)
  resample_rate: 4.0             # Hz, of that resampling
  output_rate: 8.0               # Hz, rows of the state table
  smoother: true                 # run the RTS smoother; false: the forward filter's estimate
  side_force: null               # side-force relation on a_y (separates crosswind from sideslip); null: where the aircraft has priors
  normal_force: null             # normal-force relation on a_N (alpha between vane samples); null: where the aircraft has a CNa prior
  normal_force_prior: null       # [mean, std] of CNa [1/rad]; null: the aircraft config's
  moment_relation: null          # axes with a moment relation [roll, pitch, yaw]; null: those whose controls are recorded; []: none
  std0_moment: 1.0               # prior 1-sigma of the moment-relation gains
  std0_moment_damping: [1.0, 30.0, 1.0]  # prior 1-sigma of the rate derivatives, roll / pitch / yaw
  q_moment: 0.001                # random walk of the moment-relation gains [1/sqrt(s)]
  q_moment_bias: 0.001           # random walk of l_0, m_0, n_0 [1/sqrt(s)]
  ground_vertical_wind: true     # W_D = 0 pseudo-measurements on the ground (fixes the alpha-vane bias)
  gps_position: true             # feed lat/lon as positions (fixes the heading bias) where the record has no V_N, V_E
  recorded_wind: false           # feed the recorder's wind channels as measurements
  runway_heading: null           # runway axes for W_x, W_y [rad]; null: the record's (see record.runway_heading_deg)
  gravity: null                  # [m/s^2]; null: WGS-84 normal gravity at the GPS latitude, else 9.80665
  gate_sigma: 5.0                # innovations beyond this many sigma are gated as outliers
  max_consecutive_gated: 3       # after this many gated samples in a row, the next is accepted (a step is not an outlier)
  nis_limit: 10.0                # divergence check: moving mean of the normalised innovation squared above this
  nis_window: 20                 # samples of that moving mean
  observability_threshold: 0.5   # ObservabilityWarning when the median sideslip/crosswind observability is below
  max_input_gap: 1.0             # s; accelerometer gaps longer than this are reported
  gap_accel_std: 1.0             # m/s^2 of white noise on the velocity inside such gaps
  h_radio_max: 750.0             # m; radio heights above are not used (terrain)
  measurement_std: {}            # 1-sigma noise per channel, overriding the defaults (e.g. {alpha: 0.005})
  q_velocity: 0.05               # process noise [m/s/sqrt(s)]: accelerometer noise
  q_angle: 0.0001                # [rad/sqrt(s)]
  q_height: 0.05                 # [m/sqrt(s)]
  q_position: 0.05               # [m/sqrt(s)]
  q_angular_acceleration: null   # random walk of p_dot, q_dot, r_dot; one number or [roll, pitch, yaw]; null: per axis
  q_angular_acceleration_ground: 1.0  # added on the ground (the gear's moments)
  q_velocity_ground: 0.3         # added on the ground (the gear's impulses between accelerometer samples)
  moment_cn_window: 1            # samples of the 8-Hz a_N averaged for the pitch relation's CN (1: none)
  moment_thrust: true            # the pitch relation adds the engines' pitching moment (sum z_i T_i / Iyy, spool speeds)
  q_wind: 3.0                    # random walk of the wind [m/s/sqrt(s)]; about 1 suits a smooth wind
  q_accel_bias: 1.0e-05          # [m/s^2/sqrt(s)]
  q_angle_bias: 1.0e-06          # [rad/sqrt(s)]
  q_side_force: 1.0e-05          # [1/sqrt(s)]
  q_normal_force: 0.01           # random walk of CN0 [1/sqrt(s)]
  std0_velocity: 2.0             # initial 1-sigma of the state groups: m/s
  std0_angle: 0.03490658503988659      # rad (2 deg)
  std0_height: 10.0              # m
  std0_position: 50.0            # m
  std0_rate: 0.05235987755982989       # rad/s (3 deg/s)
  std0_rate_dot: 0.05235987755982989   # rad/s^2
  std0_wind: 10.0                # m/s
  std0_accel_bias: 0.196133      # m/s^2 (0.02 g)
  std0_alpha_bias: 0.017453292519943295  # rad (1 deg)
  std0_heading_bias: 0.05235987755982989 # rad (3 deg)

# --- coefficients from the 6-DOF equations (neurofuzzy.flight.coefficients.CoefficientOptions) ---
coefficients:
  k1_convention: chord           # k1 = w cbar / V (chord, the paper's) or w cbar / (2V) (semichord)
  harmonic_fit: {window: 8.0, n_frequencies: 200, min_amplitude: 0.0005, min_samples: 5}  # local fits for k1, k2
  derivative_window: 2.75        # s, Savitzky-Golay window for alpha_dot and beta_dot
  derivative_order: 2            # its polynomial order
  spool: auto                    # auto (N2 where recorded, else N1), N2 or N1
  engines: symmetric             # symmetric (merged samples of all engines) or individual
  asymmetry_tolerance: 5.0       # % spool speed; engines that differ more are warned about
  row_times: a_x                 # a row per sample of this channel, or "state" (the state table's rows)
  mass: null                     # kg; null: the aircraft config's
  ground_radio_altitude: 0.5     # m; below it a row is on the ground where no weight-on-wheels is recorded
  axial_thrust: {thrust_acceleration: 0.01, model_std: 0.005, sample_std: 0.002, parameter_walk: 0.0001, parameter_std: 3.0}

# --- the 12 coefficient models ------------------------------------------------------------------
models:
  input_sets:                    # each input list named once (processed-table columns)
    eq1: [alpha, alpha_dot, q, k1, beta, de, mach, p, h_b, hdot]                           # the paper's Eq. 1
    eq2: [alpha, beta, phi, p, r, k2, da, dr, mach, alpha_dot, beta_dot, h_b, hdot]         # the paper's Eq. 2
  coefficients: {Cx: eq1, CN: eq1, Cm: eq1, Cy: eq2, Cl: eq2, Cn: eq2}
  kinds: [flm, ffnn]             # model kinds trained for every coefficient
  rows: model_row                # boolean processed-table column of the rows the models are fitted on
                                 # (model_row: airborne and clear of flagged spikes and stuck stretches)
  flm:                           # FLM: structure search on held-out contiguous time blocks (Eq. 6), least squares (Eq. 5)
    model: {kind: flm}
    structure: {enabled: true, min_gain: 0.001, max_cells: 256, max_mfs: 4, score: val, ridge: 1.0e-06}
    fit: {method: lstsq, ridge: 1.0e-06}
    seed: 0
    split: blocks                # held-out rows: contiguous time blocks (flight data are autocorrelated)
    val_fraction: 0.2
    n_blocks: 5
    tensorboard: true
  ffnn:                          # FFNN: MSE (Eq. 7) by L-BFGS with early stopping on the held-out blocks
    model: {kind: ffnn, hidden: [16, 16], activation: tanh, dtype: float64}
    structure: {enabled: false}
    fit: {method: lbfgs, iterations: 300, lr: 1.0, patience: 30, weight_decay: 1.0e-05, checkpoint_every: 100}
    seed: 0
    split: blocks
    val_fraction: 0.2
    n_blocks: 5
    tensorboard: true

# --- ensembles behind the derivative bands --------------------------------------------------------
ensembles:
  flm_members: 20                # block-bootstrap refits of each FLM's consequents
  ffnn_members: 4                # fresh seeds of each FFNN

# --- section-VI analyses (neurofuzzy.analysis.section6.AnalysisConfig) ----------------------------
analysis:
  set_point_derivatives: [CNa, Cma, Cmde, CYb, Cnb, Cndr, Cnr, Clb, Clp]  # Table 4
  longitudinal_path: [CNa, Cma, Cmde]                # Fig. 6
  lateral_path: [CYb, Cnb, Cnr, Cndr, Clb, Clp]      # Fig. 7
  oscillatory_path: [CNa_osc, Cma_osc, Cmq_osc, Cnr_osc]
  path_model: FLM                # the model whose derivatives are drawn along the path and analysed (the paper's)
  set_points:                    # the angles of the Table-4 set points
    grid: flown                  # flown: alpha and beta at the quantiles of the airborne rows; paper: the fixed angles below
    quantiles: [0.1, 0.5, 0.9]
    resolution_deg: 0.1          # flown angles rounded to this
    alpha_deg: [0.0, 5.0, 10.0]  # grid: paper (the paper's Table 4)
    beta_deg: [0.0, -5.0, -10.0]
  set_point_overrides: {}        # inputs fixed at the set points besides the defaults, SI (e.g. {da: 0.0, dr: 0.0})
  ground_effect:
    alpha_deg: 3.0
    h_b: null                    # h/b grid; null: n_points up to h_b_max
    n_points: 25
    h_b_max: 1.0
    smoothing_h_b: 0.1
    oscillation: {k1: 0.05, k1_convention: chord, k2: 0.05, amplitude_deg: 2.5, reduced_amplitude_deg: 1.0, n_points: 64}
  hysteresis:
    beta_means_deg: [-5.0, 5.0]
    amplitude_deg: 5.0
    k2: [0.05, 0.1, 0.2]
    coefficients: [Cy, Cn]
    n_points: 72
  identifiability:
    max_relative_width: 0.5      # band width at most this fraction of |estimate|
    min_excitation: 3.0          # the input's training range at least this many perturbation steps
    min_support: 10              # training rows near the set point (within support_steps steps)
    support_steps: 2.0
    max_model_disagreement: 0.1  # FLM and FFNN within this fraction of each other
    max_variance_inflation: .inf # of the perturbed input near the set point (.inf: no check)
    # reconstruction sensitivity (neurofuzzy.analysis.reconstruction_sensitivity): compat and the
    # coefficients rerun under these alternative filter settings, every model's consequents refitted
    # on each, and a derivative that moves by more than max_reconstruction_change (relative) is
    # "reconstruction-sensitive"; []: no check
    reconstruction_variants: [no_moment_relation]
    max_reconstruction_change: 0.1
    # local-slope consistency: the coefficient fitted by least squares on the model's inputs over the
    # training rows within local_slope_steps steps of the set point in the swept angle; a model
    # derivative farther than max_local_slope_difference (relative) from that local slope is
    # "local fit disagrees" (.inf: no check); chosen on the natural tuning flights (bench/README.md,
    # issue 10 fifth pass)
    max_local_slope_difference: 0.06
    local_slope_steps: 1.0
  title: ''                      # empty: from the flight (aircraft, landing or climb, windshear or not)
  r2_target: 0.95                # held-out R^2 a model must reach (the paper's)

# --- windshear hazard (neurofuzzy.analysis.windshear.WindshearConfig) -----------------------------
windshear:
  derivative_window: 2.0         # s, local slope of the head wind (Eq. 11)
  path_length: 1000.0            # m, averaging length of F-bar (Eq. 12)
  threshold: 0.13                # F-bar alert threshold (the paper's)
  variation_window: 10.0         # s
  shear_window: 5.0              # s

# torch's intra-op threads; null: one (the models of one flight are small, and spare cores spin
# torch's waiting threads when other jobs hold them)
threads: null
