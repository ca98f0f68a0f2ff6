# The tiny campaign of the test suite: the whole DAG in a few minutes.
campaign: tiny
n_particles: 64
polydispersity: 0.2
radius_distribution: uniform
seeds: [1, 2]
laws: [power1.5, piecewise]
phi: [0.75, 0.85]
packing:
  growth_rate: 0.2
  dphi: 0.03
  ftol_rel: 1.0e-7
statics:
  ddelta: 1.0e-4
  dgamma: 1.0e-4
  nsteps: 2
  rattler_contacts: 4
  ftol_rel: 1.0e-7
quasistatic:
  dgamma: 2.0e-3
  relax: fire
  ftol_rel: 1.0e-4
  strain_max: 1
  strain_steady_min: 0.2
  precision: 0.2
  strain_transient_min: 0.3
  strain_window: null
  strain_restart: 0.1
shear:
  rate_units: G
  rates: [1.0e-1, 1.0e-2, 1.0e-3, 1.0e-4, 1.0e-5]
  strain_max: 2
  strain_steady_min: 0.5
  precision: 0.05
  strain_transient_min: 0.5
  strain_window: null
  strain_sample: 0.02
  strain_restart: 0.5
  integrator: adaptive
  law_integrator: {}
  dt_safety: 0.5
  dt_implicit: 5
  adapt_tol: 1.0e-3
  strain_step_max: 1.0e-3
  fphi: 0.01
  chain_rates: true
nearfield:
  law: piecewise
  ehd_phi: [0.85]
  mu: [0.1]
  mu_phi: [0.85]
ordering:
  threshold: 0.5             # N = 64: the disordered baseline S(k_y)/N is ~0.05
fits:
  hb_rate_G_max: null
  nearfield_rate_G_max: null

jobs:                          # how long jobs are cut and limited (analysis/runtime.py)
  checkpoint_minutes: 10       # a checkpoint at least every 10 expected one-core minutes
  time_limit_factor: 3         # scheduler time limit: (10 + 3 x expected minutes) x attempt
  time_limit_margin_minutes: 10
