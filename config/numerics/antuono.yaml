# Antuono et al. (2010)'s density diffusion instead of the presets' Fourtakas et al. (2019)
# in every flume run of the campaign (README "The campaign", A numerics override). From
# the repository, its results kept apart from the presets' own in DIR/results/:
#   snakemake --cores 2 --directory DIR --configfile config/config.yaml config/numerics/antuono.yaml -- convergence
# Each preset's gate is its row of config/calibration.tsv with this override; a preset
# without one is calibrated (its row written) by
#   snakemake --cores 2 --configfile config/config.yaml config/numerics/antuono.yaml -- results/PRESET/calibration/calibration.json
numerics: {density_diffusion_scheme: antuono}
