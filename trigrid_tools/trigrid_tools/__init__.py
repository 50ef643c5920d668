"""trigrid's offline tools: the `trigrid` command line, bag reading, inspection, pictures and
sweeps. Nothing in the nodes imports them, so matplotlib and Dask never load in a robot."""
