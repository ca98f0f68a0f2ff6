# The paper-scale campaign (N = 10,000): run it on a cluster, see README
# "Running on a cluster". Units: R = 1, E* = 1, eta_s = 1.

campaign: paper
n_particles: 10000
polydispersity: 0.2
radius_distribution: uniform
seeds: [1, 2, 3]

laws: [power1.5, power3, power5, piecewise]
phi: [0.70, 0.75, 0.80, 0.85, 0.90]

packing:
  growth_rate: 0.05          # slower growth: a denser, better relaxed close packing
  dphi: 0.01
  ftol_rel: 1.0e-8

statics:
  ddelta: 5.0e-5             # large packings rearrange at smaller strains per particle
  dgamma: 5.0e-5
  nsteps: 4
  rattler_contacts: 4

shear:
  # rates in units of G: every law and phi then reaches its yield plateau at the same
  # eta_s*gdot/G (stress within ~10% of it at 1e-7, MODEL.md); in units of E* these span
  # about 1e-12 (n = 5, phi = 0.70) to 1e-2 (piecewise, phi = 0.90)
  rate_units: G
  rates: [1.0e-1, 1.0e-2, 1.0e-3, 1.0e-4, 1.0e-5, 1.0e-6, 1.0e-7]
  strain_total: 100
  strain_steady: 80
  strain_sample: 0.05
  strain_restart: 5.0
  dt_safety: 0.5
  strain_step_max: 1.0e-3
  fphi: 0.01
  chain_rates: true

nearfield:
  law: piecewise
  ehd_phi: [0.70, 0.80, 0.90]
  mu: [0.01, 0.1, 0.5]
  mu_phi: [0.80]

ordering:
  threshold: 0.05            # S(k_y)/N of a disordered packing is ~1/N
