# The default campaign: every stage and every figure of the study, at laptop
# scale (about 15 minutes on 2 cores). Units: R = 1, E* = 1, eta_s = 1.
# Every key is documented, with its bounds, in workflow/schemas/config.schema.yaml.

campaign: default            # results go to results/default/
n_particles: 200             # paper: 10,000
polydispersity: 0.2          # std/mean of the radii
radius_distribution: uniform # flat on 1 +- 0.2*sqrt(3)
seeds: [1, 2]                # independent packings (error bars over seeds)

# force laws: Hertz and the stiffer power laws, and the piecewise generalized Hertz law
laws: [power1.5, power3, power5, piecewise]
phi: [0.70, 0.75, 0.80, 0.85]

packing:
  growth_rate: 0.1           # Lubachevsky-Stillinger growth rate (jams near phi = 0.643)
  dphi: 0.02                 # largest compression step between two relaxations
  ftol_rel: 1.0e-7           # net-force tolerance relative to the mean contact force

statics:
  ddelta: 1.0e-6             # uniaxial stretch increments, to +- nsteps*ddelta (1e-4 and 1e-5
  dgamma: 1.0e-6             # reach past the linear range at N = 200: bench/modulus_protocols.out)
  nsteps: 3
  rattler_contacts: 4        # fewer contacts: a rattler (removed recursively)
  ftol_rel: 1.0e-9           # net-force tolerance of the statics (dU ~ G ddelta^2 V is small)

quasistatic:                 # zero-rate limit: the yield stress sigma_y of every (law, phi, seed)
  dgamma: 1.0e-3             # strain per affine step
  relax: fire                # after each step: fire, abcfire (ABC-FIRE: 5% fewer iterations),
                             # cg or overdamped (steepest descent)
  ftol_rel: 1.0e-4           # net-force tolerance relative to the mean contact force
  strain_max: 3              # stop here at the latest ...
  strain_steady_min: 0.5     # ... or once the steady window is this long and
  precision: 0.1             # the error of its mean is at most 10% of it
  strain_transient_min: 1.5  # the start-up lasts at least this long (the stress creeps up
                             # over about 2 strain units: bench/quasistatic_convergence.out)
  strain_window: null        # null: window from the detected end of the start-up transient
  strain_restart: 0.25       # strain between checkpoints and stop-rule checks

shear:
  rate_units: G              # rates below are eta_s*gdot/G, G from the statics
  # the zero-rate end of each curve is the quasi-static run; every law in half decades down
  # to 3e-7, where the curves come within 1.5 sigma_y and their free Herschel-Bulkley yields
  # agree with the quasi-static ones, the low rates affordable with the adaptive step
  # (integrator below; bench/bench_lowrate.out). The Herschel-Bulkley fits take the rates up
  # to fits.hb_rate_G_max (docs/campaign.md, "What it costs")
  rates: [1.0e-1, 3.0e-2, 1.0e-2, 3.0e-3, 1.0e-3, 3.0e-4, 1.0e-4, 3.0e-5, 1.0e-5, 3.0e-6,
          1.0e-6, 3.0e-7]
  strain_max: 5              # stop here at the latest (paper: 100) ...
  strain_steady_min: 2       # ... or once the steady window is this long and
  precision: 0.05            # the error of its mean is at most 5% of it
  strain_transient_min: 1.0  # the start-up lasts at least this long (1-2 strain units:
                             # docs/model.md#cost-and-the-approach-to-the-yield-stress)
  strain_window: null        # null: window from the detected transient; 3: the last 3 strain units
  strain_sample: 0.02        # strain between two stress samples
  strain_restart: 0.5        # strain between checkpoints and stop-rule checks
  integrator: adaptive       # per run the cheapest expected of euler (forward Euler,
                             # docs/model.md#integrators), implicit (linearly implicit Euler)
                             # and adaptive (the error-controlled step): euler and implicit at
                             # the high rates, adaptive at the low (analysis/runtime.py)
  law_integrator: {}         # per law, over `integrator`
  dt_safety: 0.5             # euler: time step / stability bound of the contacts
  dt_implicit: 5             # implicit: G dt / eta_s, the time step in units of eta_s/G
  adapt_tol: 1.0e-3          # adaptive: largest local error of a step, in units of R
  strain_step_max: 1.0e-3    # and at most this strain per step
  fphi: 0.01                 # hindered-settling factor of the far-field drag
  chain_rates: true          # each rate starts from the end of the next higher one

nearfield:                   # Fig. 4: near-field drag on/off, piecewise law
  law: piecewise
  ehd_phi: [0.70, 0.80, 0.85]
  mu: [0.01, 0.1, 0.5]       # mu = 0 is the plain run
  mu_phi: [0.80]
  lowest_rate: 1.0e-5        # the near-field series stop here (forward Euler: its cost per strain
                             # unit grows as 1 / rate)

ordering:
  threshold: 0.15            # layering score S(k_y)/N (disordered: ~3/N) above which a run is kept out of the fits

fits:
  hb_rate_G_max:             # highest eta_s*gdot/G of the HB and master-curve fits: above
    sigma: 1.0e-4            # it the stress saturates (the drag acts on the non-affine
    N1: 1.0e-2               # motion); sigma's HB exponent holds near the yield only, the
    -N2: 1.0e-2              # normal stresses are too noisy there for their exponents
  nearfield_rate_G_max: 1.0e-2  # the near-field series (piecewise law, down to 1e-5): its
                             # HB form holds up to 1e-2

jobs:                          # how long jobs are cut and limited (analysis/runtime.py)
  checkpoint_minutes: 10       # a checkpoint at least every 10 expected one-core minutes
  time_limit_factor: 3         # scheduler time limit: (10 + 3 x expected minutes) x attempt
  time_limit_margin_minutes: 10
