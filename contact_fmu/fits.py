"""Moved to :mod:`contact_fmu.hertz.fits`; this alias keeps ``contact_fmu.fits`` imports working."""

from .hertz.fits import Lambda_fit, P_H_fit, delta_H_fit, phi_fit

__all__ = ["P_H_fit", "delta_H_fit", "phi_fit", "Lambda_fit"]
