"""TrenchNav's command line and dashboard: a thin shell over `planners`."""
