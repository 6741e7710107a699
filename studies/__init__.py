"""Studies: workspace and cycle-time maps, synthesis studies, the paper reproduction, report, CLI."""
