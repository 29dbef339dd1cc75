"""``sedtrack run``: the experiment folders under a root, the step each one's kind names,
run on a local process pool or a Dask cluster, resumable, then the batch step."""
