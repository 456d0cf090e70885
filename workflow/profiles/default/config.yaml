# Workflow profile for a laptop or workstation:
#   snakemake --workflow-profile workflow/profiles/default --cores 2
# (docs: https://snakemake.readthedocs.io/en/stable/executing/cli.html#profiles)
# go on with the other runs when one job fails (a run that merely goes unstable does
# not fail its job: it is recorded in its run.json)
keep-going: true
# a job killed part-way is rerun; sph resumes it from its checkpoint
rerun-incomplete: true
printshellcmds: true
show-failed-logs: true
