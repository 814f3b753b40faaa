"""Parameter-space scans of the generalised squash: island detection for one
table, scans over (b, c) grids with a resumable SQLite store, local or Dask
execution, the estimate of c-hat(b) and the parameter-space figure."""
