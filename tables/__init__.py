"""Generated β-tables of the Hertz-like problem, installed as ``contact_fmu.data``.

The files here are written by ``contact-fmu tables``; do not edit them by hand.
"""
