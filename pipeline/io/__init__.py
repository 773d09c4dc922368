"""I/O at the edges: MCAP readers and writers, lab-file importers, the Parquet store."""
