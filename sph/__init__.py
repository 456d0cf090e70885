"""sph: a 2D weakly compressible SPH solver for regularised Herschel-Bulkley flows."""
__version__ = "0.1.0"
