# The paper-scale campaign (N = 10,000): run it on a cluster (docs/cluster.md).
# Units: R = 1, E* = 1, eta_s = 1.
# A "default X" comment marks each value that departs from the default campaign
# (config/config.yaml, whose values are the schema's defaults:
# workflow/schemas/config.schema.yaml); a key without one has the default value.

campaign: paper
n_particles: 10000           # default 200
polydispersity: 0.2
radius_distribution: uniform
seeds: [1, 2, 3]             # default [1, 2]

laws: [power1.5, power3, power5, piecewise]
phi: [0.70, 0.75, 0.80, 0.85, 0.90]   # default without 0.90

packing:
  growth_rate: 0.05          # default 0.1; slower growth: a denser, better relaxed close packing
  dphi: 0.01                 # default 0.02
  ftol_rel: 1.0e-8           # default 1.0e-7

statics:
  ddelta: 5.0e-7             # default 1.0e-6; large packings rearrange at smaller strains
  dgamma: 5.0e-7             # default 1.0e-6
  nsteps: 4                  # default 3
  rattler_contacts: 4
  ftol_rel: 5.0e-12          # default 1.0e-11: the energy changes are 4x smaller

quasistatic:
  # the zero-rate end of every flow curve: the yield stress sigma_y, measured directly
  # instead of by shearing down to eta_s*gdot/G = 1e-7 (90% of the old campaign's hours)
  dgamma: 5.0e-4             # default 1.0e-3
  relax: fire
  ftol_rel: 1.0e-4
  strain_max: 5              # default 3
  strain_steady_min: 1       # default 0.5
  precision: 0.02            # default 0.1
  strain_transient_min: 2    # default 1.5
  strain_window: null
  strain_restart: 0.1        # default 0.25

shear:
  # rates in units of G: every law and phi then approaches its yield stress alike, in half
  # decades down to the paper's lowest, 1e-7, where the adaptive step (integrator below)
  # costs about what a quasi-static run does (bench/bench_lowrate.out)
  rate_units: G
  rates: [1.0e-1, 3.0e-2, 1.0e-2, 3.0e-3, 1.0e-3, 3.0e-4, 1.0e-4,   # default to 3e-7
          3.0e-5, 1.0e-5, 3.0e-6, 1.0e-6, 3.0e-7, 1.0e-7]
  strain_max: 100            # default 5; the paper's strain, now the most a run may take
  strain_steady_min: 10      # default 2
  precision: 0.01            # default 0.05
  strain_transient_min: 2    # default 1.0
  strain_window: null
  strain_sample: 0.05        # default 0.02
  strain_restart: 5.0        # default 0.5
  integrator: adaptive       # per run the cheapest expected of euler, implicit and adaptive
  law_integrator: {}
  dt_safety: 0.5             # euler: time step / stability bound of the contacts
  dt_implicit: 5             # implicit: G dt / eta_s, the time step in units of eta_s/G
  adapt_tol: 1.0e-3          # adaptive: largest local error of a step, in units of R
  strain_step_max: 1.0e-3
  fphi: 0.01
  chain_rates: true

nearfield:
  law: piecewise
  ehd_phi: [0.70, 0.80, 0.90] # default [0.70, 0.80, 0.85]
  mu: [0.01, 0.1, 0.5]
  mu_phi: [0.80]

ordering:
  threshold: 0.05            # default 0.15; S(k_y)/N of a disordered packing is ~1/N

fits:
  hb_rate_G_max: {sigma: 1.0e-4, N1: 1.0e-2, -N2: 1.0e-2}   # sigma near the yield only

jobs:                          # how long jobs are cut and limited (analysis/runtime.py)
  checkpoint_minutes: 10       # a checkpoint at least every 10 expected one-core minutes
  time_limit_factor: 3         # scheduler time limit: (10 + 3 x expected minutes) x attempt
  time_limit_margin_minutes: 10
