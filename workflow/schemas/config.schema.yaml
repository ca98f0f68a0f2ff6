$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  Configuration of an SPG flow campaign. Units: mean radius R = 1, contact
  modulus E* = 1, solvent viscosity eta_s = 1.
type: object
additionalProperties: false
$defs:
  law:
    description: >
      An elastic force law of pair_style spg: 'power<n>', the power law eps^n with any
      exponent n > 1 that the plugin accepts (it refuses n <= 1), written as a plain
      decimal without leading or trailing zeros (power1.5, power2, power2.5, power3,
      power5, power10; not power1, power0.5, power2.0 or power1e3), or 'piecewise', the
      piecewise generalized Hertz law. The same pattern names the laws of
      shear.law_rates and shear.law_integrator.
    type: string
    pattern: "^(piecewise|power(([2-9]|[1-9][0-9]+)(\\.[0-9]*[1-9])?|1\\.[0-9]*[1-9]))$"
  rate_window:
    description: >
      The highest eta_s*gdot/G of a flow fit: null (every rate), one number for every
      quantity, or one per quantity (sigma, N1, -N2; a quantity left out takes every rate).
    oneOf:
      - type: "null"
      - type: number
        exclusiveMinimum: 0.0
      - type: object
        additionalProperties: false
        minProperties: 1
        properties:
          sigma: {type: number, exclusiveMinimum: 0.0}
          N1: {type: number, exclusiveMinimum: 0.0}
          -N2: {type: number, exclusiveMinimum: 0.0}
required: [campaign, n_particles, polydispersity, radius_distribution, seeds, laws, phi,
           packing, statics, quasistatic, shear, nearfield, ordering, fits, jobs]
properties:
  campaign:
    description: >
      Name of the campaign: results go to results/<campaign>/. Letters, digits,
      '-' and '_' only, so that it can never escape results/ or reach a shell.
    type: string
    pattern: "^[A-Za-z0-9][A-Za-z0-9_-]{0,63}$"
    default: default
  n_particles:
    description: Number of particles N.
    type: integer
    minimum: 16
    maximum: 1000000
    default: 200
  polydispersity:
    description: Standard deviation / mean of the radii.
    type: number
    minimum: 0.0
    maximum: 0.4
    default: 0.2
  radius_distribution:
    description: Shape of the radius distribution.
    type: string
    enum: [uniform, lognormal, gaussian]
    default: uniform
  seeds:
    description: Seeds of the independent packings (at least two for error bars).
    type: array
    items: {type: integer, minimum: 0, maximum: 2147483647}
    minItems: 1
    uniqueItems: true
  laws:
    description: >
      Elastic force laws: power laws eps^n, 'power<n>' with any n > 1 (power1.5 is
      Hertz; the study's are n = 1.5, 3, 5), and the piecewise generalized Hertz law.
    type: array
    items: {$ref: "#/$defs/law"}
    minItems: 1
    uniqueItems: true
  phi:
    description: Volume fractions of the statics and flow curves, above close packing.
    type: array
    items: {type: number, exclusiveMinimum: 0.64, maximum: 0.95}
    minItems: 1
    uniqueItems: true
  packing:
    description: Hard-sphere growth and compression into the soft regime.
    type: object
    additionalProperties: false
    required: [growth_rate, dphi, ftol_rel]
    properties:
      growth_rate:
        description: Dimensionless Lubachevsky-Stillinger growth rate.
        type: number
        exclusiveMinimum: 0.0
        maximum: 1.0
        default: 0.1
      dphi:
        description: Largest step in phi between two relaxations of the compression.
        type: number
        exclusiveMinimum: 0.0
        maximum: 0.05
        default: 0.02
      ftol_rel:
        description: Net-force tolerance of the relaxations, relative to the mean contact force.
        type: number
        exclusiveMinimum: 0.0
        maximum: 1.0e-3
        default: 1.0e-7
  statics:
    description: Quasi-static deformations that measure the shear modulus.
    type: object
    additionalProperties: false
    required: [ddelta, dgamma, nsteps]
    properties:
      ddelta:
        description: Increment of the uniaxial extension ratio delta.
        type: number
        exclusiveMinimum: 0.0
        maximum: 0.05
        default: 1.0e-6
      dgamma:
        description: Increment of the simple-shear strain gamma.
        type: number
        exclusiveMinimum: 0.0
        maximum: 0.05
        default: 1.0e-6
      nsteps:
        description: Number of increments of each deformation.
        type: integer
        minimum: 2
        maximum: 50
        default: 3
      rattler_contacts:
        description: Particles with fewer contacts are rattlers (removed recursively).
        type: integer
        minimum: 1
        maximum: 12
        default: 4
      ftol_rel:
        description: >
          Net-force tolerance of the statics' relaxations (the reference state and every
          protocol step), relative to the mean contact force: tighter than the packings',
          because the protocols' energy changes are of order G ddelta^2 V.
        type: number
        exclusiveMinimum: 0.0
        maximum: 1.0e-3
        default: 1.0e-9
  quasistatic:
    description: >
      Athermal quasi-static shear per (law, phi, seed), the zero-rate limit: affine
      tilt steps of the Lees-Edwards box, each relaxed to mechanical equilibrium; its
      steady mean sigma_xy is the yield stress sigma_y.
    type: object
    additionalProperties: false
    properties:
      dgamma:
        description: Strain of one affine step (xy tilt / Ly), 0 < dgamma < 0.05.
        type: number
        exclusiveMinimum: 0.0
        exclusiveMaximum: 0.05
        default: 1.0e-3
      relax:
        description: >
          Relaxation after each step: 'fire' (FIRE 2.0, its time step from the contact
          stiffness and kept below its stability bound), 'abcfire' (ABC-FIRE, the same with
          bias-corrected velocity mixing: 5% fewer iterations), 'cg' (conjugate gradients),
          or 'overdamped' (steepest descent: the equation of motion without flow, the
          faithful zero-rate dynamics, slowest).
        type: string
        enum: [fire, abcfire, cg, overdamped]
        default: fire
      ftol_rel:
        description: Net-force tolerance of each relaxation, relative to the mean contact force.
        type: number
        exclusiveMinimum: 0.0
        maximum: 1.0e-2
        default: 1.0e-4
      strain_max:
        description: >
          Largest strain of a run: it stops here if the stop rule has not stopped it
          before (the HDF5 file says which, in stop_reason).
        type: number
        exclusiveMinimum: 0.0
        maximum: 10000
        default: 3
      strain_steady_min:
        description: >
          Shortest steady window (strain) the stop rule accepts; at most strain_max.
        type: number
        minimum: 0.0
        default: 0.5
      precision:
        description: >
          The stop rule: a run stops once the standard error of its steady mean
          sigma_xy is at most precision x |mean| (with strain_steady_min of steady
          window and no drift between its halves), checked every strain_restart.
        type: number
        exclusiveMinimum: 0.0
        maximum: 1.0
        default: 0.1
      strain_transient_min:
        description: >
          The steady window never starts before this strain: the start-up transient
          lasts at least this long (quasi-static runs from a relaxed packing: the stress
          creeps up over about 2 strain units, bench/quasistatic_convergence.out).
        type: number
        minimum: 0.0
        default: 1.5
      strain_window:
        description: >
          null: the steady window starts where the start-up transient ends, found in
          the sigma_xy series (docs/campaign.md, "The zero-rate limit and the stop
          rule"); a number: the fixed last strain_window strain units (the paper's
          choice, 80 of 100).
        type: [number, "null"]
        exclusiveMinimum: 0.0
        default: null
      strain_restart:
        description: Strain between two checkpoints and stop-rule checks.
        type: number
        exclusiveMinimum: 0.0
        default: 0.25
  shear:
    description: Steady-shear runs.
    type: object
    additionalProperties: false
    required: [rate_units, rates]
    properties:
      rate_units:
        description: >
          Units of the rates: 'Estar' for eta_s*gdot/E*, 'G' for eta_s*gdot/G, with G
          the mean over seeds of the statics of the same (law, phi).
        type: string
        enum: [Estar, G]
        default: G
      rates:
        description: Shear rates in the units of rate_units, all positive.
        type: array
        items: {type: number, exclusiveMinimum: 0.0, maximum: 1.0}
        minItems: 1
        uniqueItems: true
      law_rates:
        description: >
          Rates per law (same units), replacing 'rates' for the laws listed: laws whose
          stress falls slower or faster than the others' may need other low ends. Laws
          listed here that the campaign does not run are ignored. Default: none, so that
          a campaign that sets its own rates gets them for every law (config/config.yaml
          stops the piecewise law at 1e-6).
        type: object
        default: {}
        additionalProperties: false
        patternProperties:
          "^(piecewise|power(([2-9]|[1-9][0-9]+)(\\.[0-9]*[1-9])?|1\\.[0-9]*[1-9]))$":
            type: array
            items: {type: number, exclusiveMinimum: 0.0, maximum: 1.0}
            minItems: 1
            uniqueItems: true
      strain_max:
        description: >
          Largest strain of a run: it stops here if the stop rule has not stopped it
          before (the HDF5 file says which, in stop_reason).
        type: number
        exclusiveMinimum: 0.0
        maximum: 10000
        default: 5
      strain_steady_min:
        description: >
          Shortest steady window (strain) the stop rule accepts; at most strain_max.
        type: number
        minimum: 0.0
        default: 2
      precision:
        description: >
          The stop rule: a run stops once the standard error of its steady mean
          sigma_xy is at most precision x |mean| (with strain_steady_min of steady
          window and no drift between its halves), checked every strain_restart.
        type: number
        exclusiveMinimum: 0.0
        maximum: 1.0
        default: 0.05
      strain_transient_min:
        description: >
          The steady window never starts before this strain: the start-up transient
          lasts at least this long (quasi-static runs from a relaxed packing: the stress
          creeps up over about 2 strain units, bench/quasistatic_convergence.out).
        type: number
        minimum: 0.0
        default: 1.0
      strain_window:
        description: >
          null: the steady window starts where the start-up transient ends, found in
          the sigma_xy series (docs/campaign.md, "The zero-rate limit and the stop
          rule"); a number: the fixed last strain_window strain units (the paper's
          choice, 80 of 100).
        type: [number, "null"]
        exclusiveMinimum: 0.0
        default: null
      strain_restart:
        description: Strain between two checkpoints and stop-rule checks.
        type: number
        exclusiveMinimum: 0.0
        default: 0.5
      strain_sample:
        description: Strain between two stress samples.
        type: number
        exclusiveMinimum: 0.0
        default: 0.02
      integrator:
        description: >
          Time integrator of the shear runs (fix spg/overdamped): euler, forward Euler
          (the specified scheme, docs/model.md#integrators; its step is bound by the
          stability of the stiffest contact modes), implicit, linearly implicit Euler (its step is bound by accuracy;
          no near-field drag), or adaptive, the error-controlled step (shear.adapt_tol;
          no near-field drag), taken where it is expected cheapest of the three
          (analysis/runtime.py, shear_integrator). docs/plugin.md, "Integrators".
        type: string
        enum: [euler, implicit, adaptive]
        default: adaptive
      law_integrator:
        description: >
          Integrator per law, replacing 'integrator' for the laws listed (e.g. {power5:
          implicit} keeps the fixed implicit step for it). The near-field runs always use
          euler. Laws listed here that the campaign does not run are ignored. Default: none
          (as in config/config.yaml).
        type: object
        default: {}
        additionalProperties: false
        patternProperties:
          "^(piecewise|power(([2-9]|[1-9][0-9]+)(\\.[0-9]*[1-9])?|1\\.[0-9]*[1-9]))$":
            type: string
            enum: [euler, implicit, adaptive]
      dt_safety:
        description: >
          Integrator euler: the time step as a fraction of the stability bound 2 / (M
          lambda_max) of the contacts.
        type: number
        exclusiveMinimum: 0.0
        maximum: 1.0
        default: 0.5
      dt_implicit:
        description: >
          Integrator implicit: the time step in units of eta_s / G, the stress relaxation
          time of the packing (G from its statics). The step is stable at any size; its
          bound is accuracy, which follows G dt: the start-up stress of the stiff laws is
          within 1% of forward Euler's up to G dt = 5 (0.7%; 0.9% at 7;
          tests/plugin/test_spg_implicit_startup.py, bench/bench_integrator.out).
        type: number
        exclusiveMinimum: 0.0
        maximum: 10.0
        default: 5
      adapt_tol:
        description: >
          Integrator adaptive: the largest local error of a step, a displacement in units of
          the mean radius R (docs/model.md#the-adaptive-step). The start-up stress of the
          stiff laws is within 0.5% of forward Euler's at 1e-3
          (tests/plugin/test_spg_implicit_startup.py).
        type: number
        exclusiveMinimum: 0.0
        maximum: 1.0e-2
        default: 1.0e-3
      strain_step_max:
        description: >
          Largest strain per time step: at high rates the time step is cut so that the
          affine displacement of neighbours per step stays small compared with their overlaps.
        type: number
        exclusiveMinimum: 0.0
        maximum: 0.1
        default: 1.0e-3
      fphi:
        description: Hindered-settling factor f_phi of the far-field drag.
        type: number
        exclusiveMinimum: 0.0
        maximum: 1.0
        default: 0.01
      chain_rates:
        description: >
          Start each rate from the end state of the next higher rate instead of the
          quiescent packing, which saves the start-up transient.
        type: boolean
        default: true
  nearfield:
    description: The near-field comparison (paper Fig. 4), run in addition to the plain flow curves.
    type: object
    additionalProperties: false
    required: [law, ehd_phi, mu, mu_phi]
    properties:
      law:
        description: Force law of the near-field runs; must also be listed in laws.
        $ref: "#/$defs/law"
        default: piecewise
      ehd_phi:
        description: Volume fractions with elastohydrodynamic drag on (each must be in phi).
        type: array
        items: {type: number, exclusiveMinimum: 0.64, maximum: 0.95}
        uniqueItems: true
      mu:
        description: Sliding-friction coefficients (mu = 0 is the plain run).
        type: array
        items: {type: number, exclusiveMinimum: 0.0, maximum: 10.0}
        uniqueItems: true
      mu_phi:
        description: Volume fractions of the friction series (each must be in phi).
        type: array
        items: {type: number, exclusiveMinimum: 0.64, maximum: 0.95}
        uniqueItems: true
      lowest_rate:
        description: >
          The near-field series take the rates of their law down to this one (units of
          shear.rate_units): they run forward Euler (the implicit steps refuse the
          velocity-dependent drag), whose cost per strain unit grows as 1 / rate (75-100 s a
          run at 1e-6 and N = 200, against 20-30 s for the adaptive step of a plain run).
        type: number
        exclusiveMinimum: 0.0
        default: 1.0e-5
  ordering:
    description: Detection of shear-induced layering, which keeps a run out of the fits.
    type: object
    additionalProperties: false
    required: [threshold]
    properties:
      threshold:
        description: Layering score above which a run is flagged as ordered.
        type: number
        exclusiveMinimum: 0.0
        default: 0.15
  fits:
    description: Choices of the flow-curve fits.
    type: object
    additionalProperties: false
    properties:
      hb_rate_G_max:
        description: >
          Highest eta_s*gdot/G of the Herschel-Bulkley and master-curve fits (null:
          every rate), one for all quantities or one per quantity (sigma, N1, -N2; a
          quantity left out takes every rate). Above it the stress saturates, because the
          far-field drag acts on the non-affine motion only, and a single power law no
          longer holds: the slope of ln(sigma - sigma_y) is 0.5-0.9 up to 1e-4 and, for
          Hertz and n = 3, 0.2-0.5 above, so the default fits sigma up to 1e-4 and the
          noisier normal stresses up to 1e-2 (docs/campaign.md, "HB range"). The near-field series take
          nearfield_rate_G_max instead. A curve with fewer than four rates in its window
          takes its four lowest.
        $ref: "#/$defs/rate_window"
        default: {sigma: 1.0e-4, N1: 1.0e-2, -N2: 1.0e-2}
      nearfield_rate_G_max:
        description: >
          As hb_rate_G_max, for the near-field series (nearfield): they stop at
          nearfield.lowest_rate, and their law's (piecewise) slope of ln(sigma - sigma_y)
          stays 0.48-0.60 up to 1e-2, so they are fitted up to 1e-2 in every quantity
          (null: every rate).
        $ref: "#/$defs/rate_window"
        default: 1.0e-2
  jobs:
    description: >
      How the long LAMMPS jobs (shear and quasi-static runs) are cut into checkpointed
      chunks and how long a scheduler lets them run. Each job's one-core wall time is
      estimated from the stiffness of its own start configuration (analysis/runtime.py).
    type: object
    additionalProperties: false
    required: [checkpoint_minutes, time_limit_factor, time_limit_margin_minutes]
    properties:
      checkpoint_minutes:
        description: >
          A checkpoint (and a stop-rule check) at least every this many minutes of
          expected one-core time: the chunk strain is strain_restart / 2^k, the largest
          that fits. It depends on the config and the recorded stiffness only, so the same
          campaign is cut the same way on any machine.
        type: number
        exclusiveMinimum: 0.0
        default: 10
      time_limit_factor:
        description: >
          Time limit (resource runtime, minutes) = (time_limit_margin_minutes +
          time_limit_factor x the expected one-core minutes) x the attempt; a run that
          reaches it is resubmitted (profile retries) and resumes from its checkpoint.
        type: number
        exclusiveMinimum: 0.0
        default: 3
      time_limit_margin_minutes:
        description: Minutes added to every time limit (start-up, a slow node, a queue).
        type: number
        minimum: 0.0
        default: 10
