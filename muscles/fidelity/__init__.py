"""The muscle model measured against real facial motion: fit FAPs to a scanned shape, tune the rig to shapes.

`fit` finds the low-level FAPs whose deformation best matches a target shape (same vertices, same order) and
says how far it remains; `tune` adjusts muscle radii and ellipses, within tight bounds, to lower that
distance over several shapes. docs/muscles.md ("Fidelity") gives the rules and the figures.
"""
