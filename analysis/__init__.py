"""analysis: post-processing of the files `sph` writes (diagnostics, campaign, figures)."""

__version__ = "0.1.0"
