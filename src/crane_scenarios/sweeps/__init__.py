"""Parameter sweeps on Dask: sweep files, one run on a worker, metrics, figures."""
