"""Studies behind analysis/baseline_results.md, each runnable as
``python -m analysis.studies.<name>``; their drawings and tables go into ``figures/``."""
