"""Parameter studies: grids and Monte Carlo over scenario keys, run on dask.distributed."""
