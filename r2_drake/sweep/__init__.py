"""Sweeps and Monte Carlo campaigns: many experiment runs spread over Dask workers
(`r2-sim sweep`). `spec` reads the typed spec, `plan` turns it into runs (`task`: one run as
sent), `worker` runs one, `results`, `plots` and `report` write the table, its plots and the
campaign figures, `runner` drives a LocalCluster or any Dask cluster."""
