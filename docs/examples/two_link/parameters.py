"""Numbers of the two-link planar arm (urdf/two_link_planar.urdf carries the same ones).

Uniform slender links: centre of mass at mid-length, I = m l^2 / 12 about it.
Units: kg, m, kg m^2, m/s^2.
"""

m1, m2 = 1.0, 0.8
l1, l2 = 0.5, 0.4
lc1, lc2 = l1 / 2, l2 / 2
I1, I2 = m1 * l1**2 / 12, m2 * l2**2 / 12
g = 9.81
