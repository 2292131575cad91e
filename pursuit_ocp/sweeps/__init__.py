"""Weight sweeps: the sweep file, the SQLite result store, and the runner (process pool or Dask)."""
