"""Operator families: spectral (Fourier, spherical harmonics) and finite volume.

Each family is a small module; :mod:`.base` defines the interface they share. The
spherical-harmonic family imports ducc0 and is imported only for spectral sphere grids.
"""
