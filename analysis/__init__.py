"""Analysis of soft-particle-glass simulations: statics, flow curves, fits and figures.

Units throughout: mean radius R = 1, contact modulus E* = 1, solvent viscosity
eta_s = 1. Stresses are in E*, times in eta_s/E*, shear rates in E*/eta_s.
"""

__version__ = "0.1.0"
