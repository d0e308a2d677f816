"""From records to a route: the walk, step detection, the heading methods, the route, the pipeline.

`walk` (records with elapsed time), `steps` (Eq. 6.36-6.38), `heading/` (the seven methods of
thesis §6.3 and the magnetometer calibration), `route` (positions, viewpoints, loop closure)
and `pipeline` (batch `process` and the incremental `LiveProcessor`).
"""
