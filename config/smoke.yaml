# The smoke campaign: every stage, job kind and figure of the default campaign on a
# tiny grid, in about 3 minutes on 2 cores (2 min 40 s and 6 min 40 s measured on 2
# cores shared with other work, load averages 2 to 4 and 4 to 6), to check an
# installation or a change end to end before a real campaign:
# `make run CONFIG=config/smoke.yaml`. Its numbers are not physics: N = 64, two laws,
# two phi, strains of 1 to 2. It is the test suite's tiny campaign
# (tests/workflow/config_tiny.yaml) under its own name, so the suite runs it.
# Units: R = 1, E* = 1, eta_s = 1. A "default X" comment marks each value that departs
# from the default campaign (config/config.yaml); every key is documented, with its
# bounds, in workflow/schemas/config.schema.yaml.

campaign: smoke              # results/smoke/, logs/smoke/, benchmarks/smoke/
n_particles: 64              # default 200
polydispersity: 0.2
radius_distribution: uniform
seeds: [1, 2]                # two seeds: the seed means and their errors are exercised

laws: [power1.5, piecewise]  # default all four; Hertz and a stiff law
phi: [0.75, 0.85]            # default 0.70 ... 0.85; the statics fits needing 3 or 4 phi fail

packing:
  growth_rate: 0.2           # default 0.1: a faster, looser hard-sphere packing
  dphi: 0.03                 # default 0.02
  ftol_rel: 1.0e-7

statics:
  ddelta: 1.0e-4             # default 1.0e-6: coarser steps, to a looser tolerance (a cheaper
  dgamma: 1.0e-4             # default 1.0e-6   cross-check of the linear-response G)
  nsteps: 2                  # default 3
  rattler_contacts: 4
  ftol_rel: 1.0e-7           # default 1.0e-9

quasistatic:
  dgamma: 2.0e-3             # default 1.0e-3
  relax: fire
  ftol_rel: 1.0e-4
  strain_max: 1              # default 3
  strain_steady_min: 0.2     # default 0.5
  precision: 0.2             # default 0.1
  strain_transient_min: 0.3  # default 1.5
  strain_window: null
  strain_restart: 0.1        # default 0.25: several chunks, each checkpointed and checked

shear:
  rate_units: G
  rates: [1.0e-1, 1.0e-2, 1.0e-3, 1.0e-4, 1.0e-5]   # default in half decades to 1e-6; chained
  strain_max: 2              # default 5: most runs stop here, not by precision
  strain_steady_min: 0.5     # default 2
  precision: 0.05
  strain_transient_min: 0.5  # default 1.0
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

nearfield:                   # one EHD and one friction series, both at phi = 0.85
  law: piecewise
  ehd_phi: [0.85]            # default [0.70, 0.80, 0.85]
  mu: [0.1]                  # default [0.01, 0.1, 0.5]
  mu_phi: [0.85]             # default [0.80], not in this campaign

ordering:
  threshold: 0.5             # default 0.15; N = 64: the disordered baseline S(k_y)/N is ~0.05

fits:
  hb_rate_G_max: null        # default sigma to 1e-4; every rate fitted: four are all a curve has
  nearfield_rate_G_max: null  # default 1.0e-2; every rate

jobs:
  checkpoint_minutes: 10
  time_limit_factor: 3
  time_limit_margin_minutes: 10
