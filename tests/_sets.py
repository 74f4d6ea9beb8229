"""Parameter sets the tests share (SI units, towedwheel.params.TowedWheelParams)."""

from towedwheel.params import TowedWheelParams

# two random sets of the verdict's sample (study_verdict.py --seed 41: #3 and #0), each
# from psi(0) = 0.05 rad: at #3 the tails' damping carries |F_y| to about 100 mu_s F_z,
# at #0 to 1.40 mu_s F_z (near the limit: a wrong threshold fails here)
FAR = TowedWheelParams(v=23.18, l=0.0521, sigma=0.235, a=0.0364, J_A=26.61, k=5.09e7,
                       b=81440.0, b_t=0.0, F_z=464.4, mu_s=1.0, mu_d=0.7, m=1.0,
                       l_c=0.02605)
NEAR = TowedWheelParams(v=3.005, l=0.0401, sigma=0.8182, a=0.1283, J_A=9690.0, k=2.032e7,
                        b=32510.0, b_t=0.0, F_z=11420.0, mu_s=1.0, mu_d=0.7, m=1.0,
                        l_c=0.02005)
