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
  rate_units: Estar          # eta_s*gdot/E*, spanning 1e-12 ... 1e-4 as each law needs
  rates: [1.0e-4, 1.0e-5, 1.0e-6, 1.0e-7, 1.0e-8, 1.0e-9, 1.0e-10]
  law_rates:                 # the softer laws have smaller G and need lower rates
    power3: [1.0e-5, 1.0e-6, 1.0e-7, 1.0e-8, 1.0e-9, 1.0e-10, 1.0e-11]
    power5: [1.0e-6, 1.0e-7, 1.0e-8, 1.0e-9, 1.0e-10, 1.0e-11, 1.0e-12]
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
