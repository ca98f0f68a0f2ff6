# The campaign of the cluster tests: one law, one phi, one seed, two chained rates.
# The low rate runs a few seconds (about 370,000 steps of N = 64), long enough to be
# killed midway, with three checkpoints to resume from.
campaign: cluster
n_particles: 64
polydispersity: 0.2
radius_distribution: uniform
seeds: [1]
laws: [power1.5]
phi: [0.85]
packing:
  growth_rate: 0.2
  dphi: 0.03
  ftol_rel: 1.0e-7
statics:
  ddelta: 1.0e-4
  dgamma: 1.0e-4
  nsteps: 2
  rattler_contacts: 4
quasistatic:
  dgamma: 2.0e-3
  relax: fire
  ftol_rel: 1.0e-4
  strain_max: 0.4
  strain_steady_min: 0.2
  precision: 0.2
  strain_transient_min: 0.1
  strain_window: null
  strain_restart: 0.1
shear:
  rate_units: G
  rates: [1.0e-1, 1.0e-6]
  strain_max: 2
  strain_steady_min: 0.5
  precision: 1.0e-6
  strain_transient_min: 0.0
  strain_window: 1
  strain_sample: 0.02
  strain_restart: 0.5
  dt_safety: 0.5
  strain_step_max: 1.0e-3
  fphi: 0.01
  chain_rates: true
nearfield:
  law: power1.5
  ehd_phi: []
  mu: []
  mu_phi: []
ordering:
  threshold: 0.5
fits:
  hb_rate_G_max: null

jobs:                          # how long jobs are cut and limited (analysis/runtime.py)
  checkpoint_minutes: 10       # a checkpoint at least every 10 expected one-core minutes
  time_limit_factor: 3         # scheduler time limit: (10 + 3 x expected minutes) x attempt
  time_limit_margin_minutes: 10
