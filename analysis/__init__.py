"""analysis: post-processing of the files `sph` writes (diagnostics, campaign, figures)."""
