"""contact_fmu: adhesive contact of a rigid sphere on a soft substrate with surface tension.

Implements Hui, Liu, Salez, Raphaël & Jagota, *Indentation of a rigid sphere into an
elastic substrate with surface tension and adhesion*, Proc. R. Soc. A (2015):
the Hertz-like integral equation (16), its β-tables, the ω-theory (28a), (33) and a
hysteresis-aware contact law exposed as an FMI 2.0 co-simulation FMU.
"""

__version__ = "0.1.0"
